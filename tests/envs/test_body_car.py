"""The half and the full car's environments (MRHalfCar-v0, MRFullCar-v0) against the quarter
car, against each other and against their own symmetries.

Every test uses the default ANFIS damper: each damper form compiles the body car's kernels
once more (about a minute on two cores)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mr_suspension_env  # noqa: F401 - registers the environments
from mr_suspension_env.base.records import S
from mr_suspension_env.engine import body_records as bp
from mr_suspension_env.engine.kernels import PARALLEL_FROM
from mr_suspension_env.envs.body_spec import make_body_config
from mr_suspension_env.roads import BumpRoad
from mr_suspension_env.vehicle.body import X
from mr_suspension_env.vehicle.full_car import FullCarParams
from mr_suspension_env.vehicle.half_car import HalfCarParams

EXACT = {"observation": "privileged", "sensor_noise": False}
#: A half car whose axles are independent quarter cars equal to the default quarter car: a
#: point-mass body (dynamic index 1) of twice its sprung mass, centred, the same springs.
QUARTERS = HalfCarParams(sprung_mass=900.0, pitch_inertia=900.0 * 1.4 * 1.4, front_distance=1.4,
                         rear_distance=1.4, spring_stiffness=(35e3, 35e3))  # fmt: skip


def _ride(env, actions, steps):
    """The body car's states (steps, 14) and output rows (steps, BQ_SIZE) under ``actions``."""
    states, rows = [], []
    for k in range(steps):
        env.step(actions(k))
        states.append(env.batch.x[0].copy())
        rows.append(env.batch.out[0].copy())
    return np.array(states), np.array(rows)


def test_a_half_car_of_two_quarter_cars_rides_as_the_quarter_car_front_and_rear():
    """Dynamic index 1, equal axles: the front corner is the quarter car on the same road
    realisation (the same seed draws the same key), the rear the same a wheelbase later (at
    0 A, so that the rear's coil has the front's history)."""
    quarter = gym.make("MRQuarterCar-v0", **EXACT).unwrapped
    half = gym.make("MRHalfCar-v0", vehicle=QUARTERS, **EXACT).unwrapped
    quarter.reset(seed=3)
    half.reset(seed=3)
    body, wheel = [], []
    off = np.array([-1.0], dtype=np.float32)
    for _ in range(300):
        quarter.step(off)
        body.append(quarter.batch.state[0, S.z_s])
        wheel.append(quarter.batch.state[0, S.z_u])
    states, _ = _ride(half, lambda k: np.array([-1.0, -1.0], dtype=np.float32), 300)
    front = states[:, X.q] - 1.4 * states[:, X.q + 1]
    rear = states[:, X.q] + 1.4 * states[:, X.q + 1]
    scale = np.abs(body).max()
    np.testing.assert_allclose(front, body, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(states[:, X.q + 3], wheel, rtol=0, atol=1e-12 * scale)
    lag = round(2.8 / 20.0 / 0.01)  # wheelbase / speed, in steps
    np.testing.assert_allclose(rear[lag:], body[:-lag], rtol=0, atol=1e-12 * scale)
    assert np.abs(rear[:lag]).max() < 1e-12 * scale  # level road until the rear wheel reaches it


def test_a_half_car_under_changing_currents_front_corner_is_the_quarter_car():
    quarter = gym.make("MRQuarterCar-v0", **EXACT).unwrapped
    half = gym.make("MRHalfCar-v0", vehicle=QUARTERS, **EXACT).unwrapped
    quarter.reset(seed=5)
    half.reset(seed=5)
    commands = np.random.default_rng(0).uniform(-1, 1, 200).astype(np.float32)
    body = []
    for u in commands:
        quarter.step(np.array([u]))
        body.append(quarter.batch.state[0, S.z_s])
    states, _rows = _ride(half, lambda k: np.array([commands[k], 0.0], dtype=np.float32), 200)
    np.testing.assert_allclose(states[:, X.q] - 1.4 * states[:, X.q + 1], body, rtol=0,
                               atol=1e-12 * np.abs(body).max())  # fmt: skip
    assert quarter.episode_metrics()["weighted_rms"] > 0


def test_the_rear_wheels_meet_the_front_wheels_road_a_wheelbase_later():
    """The default half car (coupled axles): the road under the rear wheel, z_u - (z_u - z_r),
    is the front's delayed by wheelbase / speed, to the sample."""
    half = gym.make("MRHalfCar-v0", **EXACT).unwrapped
    half.reset(seed=1)
    states, rows = _ride(half, lambda k: np.array([0.2, -0.5], dtype=np.float32), 200)
    road = states[:, X.q + 3 : X.q + 5] - rows[:, bp.BQ.tyre_deflection : bp.BQ.tyre_deflection + 2]
    lag = round(half.config.axles.wheelbase / 20.0 / 0.01)
    assert lag == 14
    np.testing.assert_allclose(road[lag:, 1], road[:-lag, 0], rtol=0, atol=1e-12)
    assert np.all(road[:lag, 1] == 0.0) and np.abs(road[:, 0]).max() > 1e-3


def test_a_full_car_on_identical_tracks_rides_as_its_half_car_without_roll():
    """Identical corners left and right, one road under both tracks, the same currents left
    and right: no roll, and heave, pitch and each side's corners are the half car's (the full
    car's body twice the half car's), with or without anti-roll bars (they see no twist)."""
    half = gym.make("MRHalfCar-v0", **EXACT).unwrapped
    full = gym.make("MRFullCar-v0", tracks="identical", vehicle=FullCarParams(
        anti_roll_bar=(20e3, 10e3)), **EXACT).unwrapped  # fmt: skip
    half.reset(seed=7)
    full.reset(seed=7)
    commands = np.random.default_rng(1).uniform(-1, 1, (150, 2)).astype(np.float32)
    h, _ = _ride(half, lambda k: commands[k], 150)
    f, _ = _ride(full, lambda k: commands[k][[0, 0, 1, 1]], 150)
    scale = np.abs(h).max(axis=0) + 1e-30
    assert np.all(f[:, X.q + 2] == 0.0) and np.all(f[:, X.dq + 2] == 0.0)  # no roll at all
    for j_full, j_half in ((0, 0), (1, 1), (3, 3), (4, 3), (5, 4), (6, 4)):  # heave, pitch, wheels
        for offset in (X.q, X.dq):
            np.testing.assert_allclose(f[:, offset + j_full], h[:, offset + j_half], rtol=0,
                                       atol=1e-11 * scale[offset + j_half])  # fmt: skip


def test_a_one_sided_bump_rolls_the_body_and_bars_share_it():
    """A bump under the left track only: the body rolls left side up first; an anti-roll bar
    lifts the right wheel's load change on the bump side's axle."""
    rolls, right_loads = [], []
    for bars in ((0.0, 0.0), (30e3, 30e3)):
        env = gym.make("MRFullCar-v0", road=BumpRoad(height=0.05, speed=10.0), tracks="left",
                       vehicle=FullCarParams(anti_roll_bar=bars), episode_length=2.0,
                       **EXACT).unwrapped  # fmt: skip
        env.reset(seed=0)
        _, rows = _ride(env, lambda k: np.full(4, -1.0, dtype=np.float32), 200)
        rolls.append(rows[:, bp.BQ.roll])
        right_loads.append(np.abs(rows[:, bp.BQ.dynamic_tyre_load + 1]).max())
    first = np.flatnonzero(np.abs(rolls[0]) > 1e-4)[0]
    assert rolls[0][first] > 0  # left side up
    assert right_loads[0] < right_loads[1]  # the bar carries the bump to the right wheel


def test_at_rest_on_a_level_road_nothing_moves():
    for kind, corners in (("MRHalfCar-v0", 2), ("MRFullCar-v0", 4)):
        env = gym.make(kind, road="flat", episode_length=1.0, action_mode="physical",
                       **EXACT).unwrapped  # fmt: skip
        env.reset(seed=0)
        for _ in range(100):
            _obs, reward, _, _, info = env.step(np.full(corners, 0.8, dtype=np.float32))
        assert np.all(env.batch.x == 0.0) and reward == 0.0
        assert np.all(info["damper_force"] == 0.0)
        np.testing.assert_allclose(info["current"], 0.8, rtol=1e-7)
        static = np.array(env.config.axles.static_tyre_load)
        np.testing.assert_allclose(info["tyre_force"], np.repeat(static, corners // 2), rtol=1e-12)


def test_isotropic_tracks_roll_the_full_car_and_its_metrics_combine_iso_2631():
    env = gym.make("MRFullCar-v0", episode_length=5.0).unwrapped
    env.reset(seed=11)
    done = False
    while not done:
        *_, done, info = env.step(np.zeros(4, dtype=np.float32))
    m = info["episode_metrics"]
    assert m["roll_weighted_rms"] > 0 and m["pitch_weighted_rms"] > 0
    expected = np.sqrt(m["weighted_rms"] ** 2 + (0.40 * m["pitch_weighted_rms"]) ** 2
                       + (0.63 * m["roll_weighted_rms"]) ** 2)  # fmt: skip
    assert m["vibration_total_value"] == pytest.approx(expected, rel=1e-12)
    assert m["duration"] == pytest.approx(5.0)
    assert m["deflection_rms_corners"].shape == (4,)
    assert m["deflection_rms"] == pytest.approx(np.sqrt(np.mean(np.square(
        m["deflection_rms_corners"]))), rel=1e-12)  # fmt: skip


def test_the_reward_terms_sum_to_the_vibration_total_value_squared_at_their_weights():
    """With only the three comfort terms weighted, an episode's mean reward per sample is
    -(vibration total value)^2 (the rewards average the same samples the metrics sum)."""
    env = gym.make("MRFullCar-v0", episode_length=2.0, reward_weights={
        "rattle": 0.0, "road_holding": 0.0}).unwrapped  # fmt: skip
    env.reset(seed=2)
    total, done = 0.0, False
    while not done:
        _, reward, _, done, info = env.step(np.full(4, 0.5, dtype=np.float32))
        total += reward
    m = info["episode_metrics"]
    assert -total / env.config.max_steps == pytest.approx(m["vibration_total_value"] ** 2, rel=1e-9)


# 3 cars step on the calling thread, PARALLEL_FROM in numba's parallel loop
@pytest.mark.parametrize("observation, preview, n", [
    ("sensors", None, 3), ("kalman", None, 3), ("kalman-body", None, 3), ("sensors", True, 3),
    ("sensors", None, PARALLEL_FROM["body"]),
])  # fmt: skip
def test_the_vector_env_equals_single_envs_seeded_in_turn(observation, preview, n):
    kwargs = {"episode_length": 0.3, "observation": observation, "preview": preview}
    # bitwise, but the Kalman filters' matrix products round by the batch's size (1e-16)
    tolerance = (
        {"rtol": 0, "atol": 0} if observation == "sensors" else {"rtol": 1e-12, "atol": 1e-15}
    )
    vec = gym.make_vec("MRFullCar-v0", num_envs=n, vectorization_mode="vector_entry_point",
                       **kwargs)  # fmt: skip
    parallel = vec.unwrapped.batch.step_kernel.__name__ == "body_step_many"
    assert parallel == (n >= PARALLEL_FROM["body"])
    obs, _ = vec.reset(seed=20)
    singles = [gym.make("MRFullCar-v0", **kwargs) for _ in range(n)]
    first = [env.reset(seed=20 + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_allclose(obs, np.array(first), **tolerance)
    actions = np.random.default_rng(0).uniform(-1, 1, (40, n, 4)).astype(np.float32)
    for k in range(40):  # past the autoreset at step 30
        obs, reward, _, truncated, info = vec.step(actions[k])
        if k == 29:  # the episodes end: their metrics as arrays over the cars
            assert info["episode_metrics"]["deflection_rms_corners"].shape == (n, 4)
        for i, env in enumerate(singles):
            if k == 30:  # the vector env's next-step autoreset
                o, r = env.reset()[0], 0.0
            else:
                o, r, _, t, _ = env.step(actions[k, i])
                assert t == truncated[i]
            np.testing.assert_allclose(obs[i], o, **tolerance)
            assert reward[i] == r


def test_seeds_fix_roads_sensors_and_rides():
    def ride(seed):
        env = gym.make("MRFullCar-v0", episode_length=0.5)
        obs = [env.reset(seed=seed)[0]]
        obs += [env.step(np.full(4, 0.1, dtype=np.float32))[0] for _ in range(50)]
        return np.array(obs)

    np.testing.assert_array_equal(ride(4), ride(4))
    assert not np.array_equal(ride(4), ride(5))


def test_sensor_readings_are_true_values_with_the_documented_noise():
    env = gym.make("MRFullCar-v0", observation="sensors", sensor_noise={
        "body_offset": 0.0, "wheel_offset": 0.0, "height_offset": 0.0}).unwrapped  # fmt: skip
    env.reset(seed=0)
    errors = []
    for _ in range(1500):
        env.step(np.zeros(4, dtype=np.float32))
        o = env.batch.out[0]
        errors.append(o[bp.BQ.measured_body_acceleration : bp.BQ.measured_body_acceleration + 4]
                      - o[bp.BQ.body_acceleration : bp.BQ.body_acceleration + 4])  # fmt: skip
    errors = np.array(errors)
    assert errors.std(axis=0) == pytest.approx([0.01] * 4, rel=0.08)  # SensorSpec.body_noise
    assert np.abs(np.corrcoef(errors.T) - np.eye(4)).max() < 0.1  # independent corners


def test_the_environments_pass_gymnasiums_checker():
    for name in ("MRHalfCar-v0", "MRFullCar-v0"):
        env = gym.make(name, episode_length=0.2).unwrapped
        check_env(env, skip_render_check=True)
        assert env.action_space.shape == (env.config.corners,)
        assert len(env.observation_names) == env.observation_space.shape[0]


@pytest.mark.parametrize("kwargs, error, match", [
    ({"tracks": "diagonal"}, ValueError, "unknown tracks"),
    ({"road": "iso8608_harmonic", "tracks": "isotropic"}, ValueError, "isotropic"),
    ({"road": "sine"}, TypeError, "over distance"),
    ({"road_class": "Z"}, ValueError, "road class"),
    ({"observation": "kalman-wk"}, ValueError, "observation mode"),
    ({"vehicle": HalfCarParams()}, TypeError, "FullCarParams"),
    ({"reward_weights": {"comfort_unweighted": 1}}, ValueError, "unknown reward term"),
    ({"substeps": 0}, ValueError, "substeps"),
    ({"bogus": 1}, TypeError, "bogus"),
])  # fmt: skip
def test_bad_arguments_are_refused(kwargs, error, match):
    with pytest.raises(error, match=match):
        make_body_config("full", **kwargs)


def test_a_half_car_takes_identical_tracks_only():
    with pytest.raises(ValueError, match="one track"):
        make_body_config("half", tracks="left")


def test_bad_actions_are_refused_and_clips_counted():
    env = gym.make("MRFullCar-v0", episode_length=0.1).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, np.nan, 0.0, 0.0], dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2, dtype=np.float32))
    *_, info = env.step(np.array([2.0, 0.0, 0.0, 0.0], dtype=np.float32))
    assert info["action_clipped"] and info["command"][0] == pytest.approx(0.8)
    assert env.episode_metrics()["action_clips"] == 1


def test_the_ride_refuses_to_outrun_its_road():
    env = gym.make("MRHalfCar-v0", episode_length=0.05).unwrapped
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="outran its road"):
        for _ in range(200):  # 2 s on a grid of 0.05 s and a 5 m margin: the batch unchecked
            env.batch.step(np.zeros((1, 2)))


@pytest.mark.parametrize("car", ["MRHalfCar-v0", "MRFullCar-v0"])
def test_the_preview_reads_the_road_each_wheel_meets_later(car):
    """Noiseless, a wheel's reading j periods ahead is the road under it j periods later (the
    road from the wheel's height less its tyre deflection), on a bump at 10 m/s; the rear
    wheels' readings are their own road, a wheelbase behind the front's."""
    env = gym.make(car, observation="privileged", road="bump", speed=10.0,
                   preview={"noise": 0.0, "points": 11, "horizon": 0.2}).unwrapped  # fmt: skip
    corners = env.config.corners
    names = env.observation_names
    assert names[-1] == f"{env.config.corner_names[-1]}_road_ahead_10"
    assert env.observation_space.shape == (len(names),)
    env.reset(seed=0)
    readings, roads = [], []
    for _ in range(150):
        obs = env.step(np.zeros(corners, dtype=np.float32))[0]
        readings.append(obs[-corners * 11 :].reshape(corners, 11) * 0.05)  # PREVIEW_SCALE
        wheels = env.batch.x[0, 3 : 3 + corners]  # vehicle.body.X: heave, pitch, roll, wheels
        tyre = env.batch.out[0, bp.BQ.tyre_deflection : bp.BQ.tyre_deflection + corners]
        roads.append(wheels - tyre)
    readings, roads = np.array(readings), np.array(roads)
    for j in range(11):  # 0.02 s apart: two periods
        np.testing.assert_allclose(readings[:100, :, j], roads[2 * j : 100 + 2 * j], atol=1e-12)
    assert np.abs(roads).max(axis=0).min() > 0.04  # every wheel met the bump


def test_a_car_with_the_preview_sensor_rides_the_road_of_one_without():
    """The preview sensor reads further ahead than the ride: the road grid reaches further,
    the realisation is the same (the pairing of runs with and without --preview)."""
    rides = []
    for preview in (None, {"horizon": 2.0}):
        env = gym.make("MRFullCar-v0", episode_length=1.0, preview=preview).unwrapped
        env.reset(seed=7)
        done = False
        while not done:
            *_, done, info = env.step(np.zeros(4, dtype=np.float32))
        rides.append(info["episode_metrics"]["weighted_rms"])
    assert rides[0] == rides[1]


@pytest.mark.parametrize("env_id", ["MRHalfCar-v0", "MRFullCar-v0"])
def test_the_body_cars_render_their_motion(env_id):
    env = gym.make(env_id, render_mode="rgb_array", road="bump", speed=10.0)
    assert env.metadata["render_fps"] == 100  # one frame a control period
    env.reset(seed=0)
    still = env.render()
    for _ in range(55):  # onto the bump
        env.step(np.full(env.action_space.shape, 0.5, dtype=np.float32))
    moving = env.render()
    assert still.shape == moving.shape == (400, 800, 3) and still.dtype == np.uint8
    assert np.mean(still != moving) > 0.001  # the body and wheels moved, the bars rose
