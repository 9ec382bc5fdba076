"""Domain randomisation: a randomised episode is the episode of the car it drew, built the
ordinary way; the draws follow their documented distributions; bad settings are refused."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

import mr_suspension_env  # noqa: F401
from mr_suspension_env.dampers import LinearDamper
from mr_suspension_env.envs.randomisation import DRAWN, PREFIX, SCALED, Randomisation
from mr_suspension_env.envs.spec import make_config
from mr_suspension_env.vehicle import QuarterCarParams, evaluate

STEPS = 150
ACTIONS = np.random.default_rng(5).uniform(-1, 1, size=(STEPS, 1)).astype(np.float32)


def ride(env, seed: int) -> tuple[np.ndarray, dict, dict]:
    """Observations and rewards of STEPS steps of fixed random actions, the reset's info and
    the last step's info."""
    obs, reset_info = env.reset(seed=seed)
    rows = [obs]
    for action in ACTIONS:
        obs, reward, _, _, info = env.step(action)
        rows.append(np.append(obs, reward))
    return np.concatenate(rows), reset_info, info


def test_a_randomised_episode_is_the_episode_of_the_car_it_drew() -> None:
    """The randomised env's episode (observations, rewards, episode metrics) equals, bitwise,
    the env made with the drawn vehicle, speed and road class as ordinary arguments (another
    path through make_config and pack)."""
    seed, short = 21, {"episode_length": STEPS * 0.01}  # the episode ends at the last step
    randomised, info, end = ride(gym.make("MRQuarterCar-v0", randomise=True, **short), seed)
    drawn = {name: info[PREFIX + name] for name in DRAWN}
    vehicle = dataclasses.replace(QuarterCarParams(), **{name: drawn[name] for name in SCALED})
    made = gym.make("MRQuarterCar-v0", vehicle=vehicle, speed=drawn["speed"],
                    road_class=drawn["road_class"], **short)  # fmt: skip
    direct, direct_info, direct_end = ride(made, seed)
    np.testing.assert_array_equal(randomised, direct)
    assert not any(key.startswith(PREFIX) for key in direct_info)
    metrics = end["episode_metrics"]
    assert {k: v for k, v in metrics.items() if not k.startswith(PREFIX)} == (
        direct_end["episode_metrics"]
    )  # the tyre load over the drawn car's own static load
    assert metrics[PREFIX + "sprung_mass"] == drawn["sprung_mass"]


def test_nothing_drawn_is_the_plain_environment() -> None:
    """Spreads of zero and no speed or class draws: the same episode as without randomisation
    (the draws come after the road and the sensors)."""
    held = {name: 0.0 for name in SCALED} | {"speed": None, "road_classes": None}
    randomised, info, _ = ride(gym.make("MRQuarterCar-v0", randomise=held), 4)
    plain, _, _ = ride(gym.make("MRQuarterCar-v0"), 4)
    np.testing.assert_array_equal(randomised, plain)
    assert info[PREFIX + "sprung_mass"] == QuarterCarParams().sprung_mass
    assert info[PREFIX + "road_class"] == "C" and info[PREFIX + "speed"] == 20.0


def test_the_force_scale_scales_the_damper_force() -> None:
    """A linear damper of c with force scale 2 rides as a linear damper of 2c."""
    scaled = dataclasses.replace(QuarterCarParams(), damper_force_scale=2.0)
    a, _, end_a = ride(gym.make("MRQuarterCar-v0", damper=LinearDamper(3000.0, 9000.0),
                                vehicle=scaled), 2)  # fmt: skip
    b, _, end_b = ride(gym.make("MRQuarterCar-v0", damper=LinearDamper(6000.0, 18000.0)), 2)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert end_a["damper_force"] == pytest.approx(end_b["damper_force"], rel=1e-9)


def test_the_force_scale_scales_the_numpy_path_too() -> None:
    """vehicle.evaluate (the equations on numpy arrays): the scaled car's damper force is the
    scale times the damper model's own force, and its accelerations follow it."""
    damper = LinearDamper(3000.0, 9000.0)
    x = np.array([[0.01, 0.3, -0.002, -0.5]])
    z, i, road = np.zeros((1, 0)), np.array([0.4]), np.zeros(1)
    plain, _ = evaluate(QuarterCarParams(), damper, x, z, i, road, road)
    scaled, _ = evaluate(dataclasses.replace(QuarterCarParams(), damper_force_scale=2.0), damper,
                         x, z, i, road, road)  # fmt: skip
    v = QuarterCarParams().motion_ratio * (x[0, 1] - x[0, 3])
    assert scaled.damper_force[0] == pytest.approx(2.0 * damper._force(0.0, v, i, z)[0], rel=1e-12)
    doubled, _ = evaluate(QuarterCarParams(), LinearDamper(6000.0, 18000.0), x, z, i, road, road)
    np.testing.assert_allclose(scaled.body_acceleration, doubled.body_acceleration, rtol=1e-12)
    assert scaled.damper_force[0] == pytest.approx(2.0 * plain.damper_force[0], rel=1e-12)


def test_vector_env_cars_draw_as_single_envs() -> None:
    """Car i of the randomised vector env seeded s rides as the single env seeded s + i,
    across an autoreset (the second episode draws again) and with its draws in the episode
    metrics."""
    n, seed, kwargs = 3, 8, {"randomise": True, "episode_length": 0.3}
    vec = gym.make_vec("MRQuarterCar-v0", num_envs=n, vectorization_mode="vector_entry_point",
                       **kwargs)  # fmt: skip
    singles = [gym.make("MRQuarterCar-v0", **kwargs) for _ in range(n)]
    v_obs, v_info = vec.reset(seed=seed)
    starts = [env.reset(seed=seed + i) for i, env in enumerate(singles)]
    np.testing.assert_array_equal(v_obs, np.array([obs for obs, _ in starts]))
    for i, (_, info) in enumerate(starts):
        assert v_info[PREFIX + "sprung_mass"][i] == info[PREFIX + "sprung_mass"]
    masses = set()
    done = [False] * n
    for k in range(70):  # 30 steps an episode: two autoresets
        v_obs, v_rew, _, _, v_info = vec.step(np.tile(ACTIONS[k], (n, 1)))
        for i, env in enumerate(singles):
            if done[i]:
                obs, reward = env.reset()[0], 0.0
                done[i] = False
            else:
                obs, reward, _, done[i], info = env.step(ACTIONS[k])
                if done[i]:
                    metrics = info["episode_metrics"]
                    assert (
                        v_info["episode_metrics"][PREFIX + "sprung_mass"][i]
                        == (metrics[PREFIX + "sprung_mass"])
                    )
                    masses.add(metrics[PREFIX + "sprung_mass"])
            np.testing.assert_array_equal(v_obs[i], obs)
            assert v_rew[i] == reward
    assert len(masses) == 2 * n  # every episode of every car drew its own car


def test_draws_follow_their_distributions() -> None:
    """Factors uniform on [1 - spread, 1 + spread] (Kolmogorov-Smirnov against scipy's
    uniform), speeds uniform on the range, classes equally likely."""
    spec, config = Randomisation(), make_config()
    rng = np.random.default_rng(0)
    draws = [spec.draw(config, rng) for _ in range(3000)]
    for name in SCALED:
        spread, design = getattr(spec, name), getattr(config.vehicle, name)
        factors = np.array([d[name] for d in draws]) / design
        assert stats.kstest(factors, stats.uniform(1 - spread, 2 * spread).cdf).pvalue > 1e-3
    speeds = np.array([d["speed"] for d in draws])
    assert stats.kstest(speeds, stats.uniform(10.0, 20.0).cdf).pvalue > 1e-3
    counts = [sum(d["road_class"] == c for d in draws) for c in spec.road_classes]
    assert stats.chisquare(counts).pvalue > 1e-3


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"randomise": {"sprung_mass": 1.5}}, "relative spread in"),
        ({"randomise": {"sprung_mass": float("nan")}}, "relative spread in"),
        ({"randomise": {"speed": (30.0, 10.0)}}, "0 < low <= high"),
        ({"randomise": {"speed": 20.0}}, "0 < low <= high"),
        ({"randomise": {"road_classes": ("C", "Z")}}, "ISO 8608 classes"),
        ({"randomise": {"road_classes": "CD"}}, "ISO 8608 classes"),
        ({"randomise": {"road_classes": ("C", "C", "D")}}, "distinct"),
        ({"randomise": {"mass": 0.1}}, "unknown randomisation field"),
        ({"randomise": True, "road": "iso8608_harmonic"}, "needs the ISO 8608 filter road"),
        ({"randomise": True, "preview": True}, "road-preview sensor"),
    ],
)
def test_bad_randomisations_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_config(**kwargs)


def test_randomise_takes_flags_and_specs() -> None:
    assert make_config(randomise=False).randomise is None
    assert make_config(randomise=True).randomise == Randomisation()
    with pytest.raises(TypeError, match="randomise must be True, False"):
        make_config(randomise="yes")
    # without the road draws, the preview and other roads are allowed
    held_road = {"speed": None, "road_classes": None}
    assert make_config(randomise=held_road, preview=True).preview is not None
