"""The Gymnasium interface of MRQuarterCar-v0."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mr_suspension_env  # noqa: F401  (registers the environment)
from mr_suspension_env.dampers import LinearDamper

FAST = {"episode_length": 1.0}


@pytest.mark.parametrize("damper", ["anfis", "lugre", "linear"])
@pytest.mark.parametrize("observation", ["sensors", "full"])
def test_gymnasium_env_checker(damper: str, observation: str) -> None:
    env = gym.make("MRQuarterCar-v0", damper=damper, observation=observation, **FAST)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("damper", ["anfis", "lugre", "linear"])
@pytest.mark.parametrize("action_mode", ["normalized", "physical"])
def test_stable_baselines3_env_checker(damper: str, action_mode: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make("MRQuarterCar-v0", damper=damper, action_mode=action_mode, **FAST)
    sb3_checker.check_env(env, warn=False)


def test_make_without_prior_import() -> None:
    code = (
        "import gymnasium as gym; env = gym.make('mr_suspension_env:MRQuarterCar-v0'); "
        "obs, _ = env.reset(seed=0); print(obs.shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(5,)"


def rollout(seed: int, steps: int = 150, **kwargs) -> tuple[np.ndarray, np.ndarray]:
    env = gym.make("MRQuarterCar-v0", **kwargs)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs], []
    for _ in range(steps):
        obs, reward, *_ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


def test_same_seed_same_episode_bit_for_bit() -> None:
    a_obs, a_rew = rollout(5)
    b_obs, b_rew = rollout(5)
    np.testing.assert_array_equal(a_obs, b_obs)
    np.testing.assert_array_equal(a_rew, b_rew)
    c_obs, _ = rollout(6)
    assert not np.allclose(a_obs, c_obs)


def test_step_info_and_episode_metrics() -> None:
    env = gym.make("MRQuarterCar-v0", episode_length=0.5)
    env.reset(seed=1)
    for k in range(50):
        _obs, reward, terminated, truncated, info = env.step(np.array([0.2], dtype=np.float32))
        assert not terminated
        assert truncated == (k == 49)
    for key in (
        "body_acceleration",
        "suspension_deflection",
        "tyre_force",
        "current",
        "damper_force",
        "out_of_domain",
        "reward_terms",
        "episode_metrics",
    ):
        assert key in info
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert info["command"] == pytest.approx(0.48)  # 0.4 (a + 1) A
    assert info["episode_metrics"]["duration"] == pytest.approx(0.5)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0]))


def test_single_env_reports_the_core_outputs_under_their_names() -> None:
    """Every entry of the single env's observation, reward and info equals the batch's output
    row in the columns its layout names."""
    from mr_suspension_env.envs.spec import INFO_KEYS, REWARD_TERMS

    env = gym.make("MRQuarterCar-v0")
    env.reset(seed=3)
    for _ in range(20):
        obs, reward, _, _, info = env.step(np.array([1.3], dtype=np.float32))  # clipped
    batch = env.unwrapped.batch
    row, layout = batch.out[0], batch.layout
    np.testing.assert_array_equal(obs, row[layout.observation])
    assert reward == row[layout.reward]
    assert list(info["reward_terms"]) == list(REWARD_TERMS)
    for k, name in enumerate(layout.term_names):
        assert info["reward_terms"][name] == row[layout.terms][k]
    assert [key for key in info if key != "reward_terms"] == list(INFO_KEYS)
    for k, name in enumerate(INFO_KEYS):
        assert info[name] == row[layout.info][k], name
    assert info["action_clipped"] is True and isinstance(info["out_of_domain"], bool)


def test_coil_current_follows_a_first_order_lag() -> None:
    env = gym.make("MRQuarterCar-v0", road="flat", action_mode="physical")
    env.reset(seed=0)
    for _ in range(3):  # 30 ms = two time constants of 15 ms
        *_, info = env.step(np.array([0.8]))
    assert info["current"] == pytest.approx(0.8 * (1 - np.exp(-0.030 / 0.015)), rel=1e-12)


def test_every_action_type_takes_the_same_step() -> None:
    """Every action type that holds one number in the action's shape (or is one number) gives
    the same step to the bit."""
    actions = [
        np.array([0.25], dtype=np.float32),
        np.array([0.25]),
        [0.25],
        0.25,
        np.array([0.25], dtype=np.float16),
        np.array([0.25], dtype=">f8"),  # not the machine's byte order: converted
        np.float64(0.25),
    ]
    outputs = []
    for action in actions:
        env = gym.make("MRQuarterCar-v0")
        env.reset(seed=4)
        outputs.append([env.step(action)[0] for _ in range(5)])
    for other in outputs[1:]:
        np.testing.assert_array_equal(other, outputs[0])


def test_copied_and_pickled_environments_are_independent() -> None:
    """A deep copy or an unpickled copy continues exactly like the original, on its own state
    (its metrics a view of its own state again)."""
    env = gym.make("MRQuarterCar-v0")
    env.reset(seed=2)
    for _ in range(3):
        env.step(np.array([0.5], dtype=np.float32))
    copies = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    actions = [np.array([a], dtype=np.float32) for a in (-1.0, 0.3, 0.9, -0.2)]
    for action in actions:
        observation = env.step(action)[0]
        for other in copies:
            np.testing.assert_array_equal(other.step(action)[0], observation)
    for e in (env, *copies):
        assert e.unwrapped.batch.time[0] == pytest.approx(0.07)
        batch = e.unwrapped.batch
        assert np.shares_memory(batch.metrics.data, batch.state)
    metrics = [e.unwrapped.batch.metrics.result(0) for e in (env, *copies)]
    assert metrics[1] == metrics[0] and metrics[2] == metrics[0]


def test_bad_actions_fail_or_are_clipped_and_counted() -> None:
    env = gym.make("MRQuarterCar-v0", episode_length=0.05)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions must be finite"):
        env.step(np.array([np.nan]))
    with pytest.raises(ValueError, match="actions must be finite"):
        env.step(np.array([np.inf], dtype=np.float32))
    with pytest.raises(ValueError, match=r"expected an action of shape \(1,\), dtype float32"):
        env.step(np.array([0.1, 0.2]))
    *_, info = env.step(np.array([3.0]))
    assert info["action_clipped"] and info["command"] == pytest.approx(0.8)
    for _ in range(4):
        *_, info = env.step(np.array([-2.0]))
    assert info["episode_metrics"]["action_clips"] == 5


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"road_class": "Z"}, ValueError, "unknown ISO 8608 road class 'Z'"),
        ({"road": "cobbles"}, ValueError, "unknown road 'cobbles'"),
        ({"damper": "bouc-wen"}, ValueError, "unknown damper 'bouc-wen'"),
        ({"observation": "kalmann"}, ValueError, "unknown observation mode"),
        ({"action_mode": "amps"}, ValueError, "unknown action_mode"),
        ({"reward_weights": {"speed": 1.0}}, ValueError, "unknown reward term 'speed'"),
        ({"control_period": 0.0}, ValueError, "control_period"),
        ({"wheelbase": 2.7}, TypeError, "wheelbase"),
        ({"road": "sine", "road_class": "B"}, TypeError, "road_class applies"),
        ({"episode_length": float("inf")}, ValueError, "episode_length .s. must be finite"),
        ({"substeps": float("nan")}, ValueError, "substeps must be an integer"),
        ({"substeps": 10**7}, ValueError, "substeps must be an integer from 1 to 1000"),
        ({"control_period": 1e-12}, ValueError, "control_period >= 0.0001 s"),
        ({"reward_weights": [1.0]}, TypeError, "reward_weights must be a dict"),
        ({"road_kwargs": 5}, TypeError, "road_kwargs must be a dict"),
        ({"sensor_noise": {"body_noise": 1e300}}, ValueError, "from 0 to 1000"),
        ({"sensor_noise": {"body_noise": True}}, ValueError, "from 0 to 1000"),
    ],
)
def test_bad_arguments_fail_clearly(kwargs, error, message) -> None:
    with pytest.raises(error, match=message):
        gym.make("MRQuarterCar-v0", **kwargs)


def test_damper_instance_and_road_options() -> None:
    env = gym.make(
        "MRQuarterCar-v0",
        damper=LinearDamper(3000.0, None),
        road="bump",
        road_kwargs={"height": 0.03},
        speed=5.0,
        episode_length=0.1,
    )
    env.reset(seed=0)
    assert isinstance(env.unwrapped.config.damper, LinearDamper)
    assert env.unwrapped.config.road.speed == 5.0


def test_render_rgb_array() -> None:
    env = gym.make("MRQuarterCar-v0", render_mode="rgb_array", episode_length=0.1)
    env.reset(seed=0)
    env.step(np.array([0.0]))
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # something is drawn


def test_the_action_spaces_own_bounds_are_not_clips() -> None:
    # float32(0.8) = 0.800000012 A lies above 0.8 A by float32 rounding only
    env = gym.make("MRQuarterCar-v0", action_mode="physical", episode_length=0.03)
    env.reset(seed=0)
    for action in (env.action_space.high, env.action_space.low, env.action_space.high):
        *_, info = env.step(action)
        assert not info["action_clipped"]
    assert info["episode_metrics"]["action_clips"] == 0
    env.reset(seed=0)
    *_, info = env.step(np.array([0.8001], dtype=np.float32))
    assert info["action_clipped"] and info["command"] == pytest.approx(0.8)


def test_actions_of_the_wrong_type_or_shape_are_refused_with_what_is_expected() -> None:
    env = gym.make("MRQuarterCar-v0", episode_length=0.05)
    env.reset(seed=0)
    for bad in (None, "0.3", True, np.array([True])):
        with pytest.raises(TypeError, match=r"numbers of shape \(1,\), dtype float32"):
            env.unwrapped.step(bad)
    with pytest.raises(ValueError, match=r"got shape \(1, 1\)"):
        env.unwrapped.step(np.zeros((1, 1)))
    env.unwrapped.step(0.3)  # a number converts losslessly to the (1,) action
    envs = gym.make_vec("MRQuarterCar-v0", num_envs=3, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected an action of shape \(3, 1\).*got shape \(3,\)"):
        envs.step(np.zeros(3))


def test_numeric_arguments_name_themselves_and_metrics_are_readable_mid_episode() -> None:
    with pytest.raises(TypeError, match=r"speed \[m/s\] must be a number; got 'fast'"):
        gym.make("MRQuarterCar-v0", speed="fast")
    with pytest.raises(TypeError, match="episode_length"):
        gym.make("MRQuarterCar-v0", episode_length="long")
    env = gym.make("MRQuarterCar-v0", max_episode_steps=5)  # a TimeLimit shorter than 20 s
    env.reset(seed=0)
    for _ in range(5):
        *_, truncated, info = env.step(np.array([0.0], np.float32))
    assert truncated and "episode_metrics" not in info
    assert env.unwrapped.episode_metrics()["duration"] == pytest.approx(0.05)


def test_an_active_anfis_damper_is_warned_about_when_an_environment_is_made() -> None:
    import json
    from importlib.resources import files

    from mr_suspension_env.dampers import AnfisDamper

    data = json.loads((files("mr_suspension_env.dampers") / "data/anfis_paper.json").read_text())
    data["consequents"] = [[-c for c in row] for row in data["consequents"]]  # F -> -F
    active = AnfisDamper.from_dict(data)
    assert active.passivity_margin() < 0  # the fine check agrees
    with pytest.warns(UserWarning, match=r"passivity margin is -\d+ N s/m"):
        gym.make("MRQuarterCar-v0", damper=active)


def test_numpy_numbers_are_numbers() -> None:
    env = gym.make("MRQuarterCar-v0", sensor_noise={"body_noise": np.float32(0.02)},
                   substeps=np.int64(5))  # fmt: skip
    assert env.unwrapped.config.sensors.body_noise == pytest.approx(0.02)


@pytest.mark.parametrize("period", [0.01, 0.02])
def test_render_fps_is_the_control_rate(period):
    env = gym.make("MRQuarterCar-v0", control_period=period, render_mode="rgb_array")
    assert env.metadata["render_fps"] == round(1 / period)
