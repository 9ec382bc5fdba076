"""The half and full car's commanded ride (:mod:`mr_suspension_env.engine.body_adjoint`): its
samples against the environment driven by the same commands, and its adjoint gradient
against central finite differences of the ride itself."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401 - registers the environments
from mr_suspension_env.controllers.body_commanded import BodyCommandedRide
from mr_suspension_env.engine.body_adjoint import DEFLECTION, ROLL, SAMPLE_SIZE, SEAT, TYRE
from mr_suspension_env.envs.body_spec import make_body_config
from mr_suspension_env.metrics import weighted_acceleration

SEED = 1_000_003
ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0, "episode_length": 1.0}
IDS = {"half": "MRHalfCar-v0", "full": "MRFullCar-v0"}


@pytest.fixture(scope="module", params=["half", "full"])
def ride(request):
    config = make_body_config(request.param, **ROAD)
    return request.param, config, BodyCommandedRide(config, parallel=False)


def _commands(config, seed: int) -> np.ndarray:
    """Random commands of every damper, as float32 actions carry them."""
    shape = (1, config.max_steps, config.corners)
    return np.random.default_rng(seed).uniform(0.0, 0.8, shape).astype(np.float32).astype(float)


def test_the_ride_is_the_environment_driven_by_the_same_commands(ride):
    kind, config, commanded = ride
    commands = _commands(config, 1)
    road_z, road_v = commanded.road_stages([SEED])
    samples, _ = commanded.run(commands, np.zeros((1, commanded.start_size)), road_z, road_v)
    env = gym.make(IDS[kind], **ROAD, action_mode="physical")
    env.reset(seed=SEED)
    for k in range(config.max_steps):
        _, _, _, truncated, info = env.step(commands[0, k].astype(np.float32))
    assert truncated
    metrics = info["episode_metrics"]
    c = config.corners
    static = commanded.static_load[:, None]
    aw = np.sqrt(np.mean(weighted_acceleration(samples[0, SEAT], commanded.h) ** 2))
    deflection = np.sqrt(np.mean(samples[0, DEFLECTION : DEFLECTION + c] ** 2, axis=1))
    tyre = np.sqrt(np.mean(((samples[0, TYRE : TYRE + c] - static) / static) ** 2, axis=1))
    assert aw == pytest.approx(metrics["weighted_rms"], rel=1e-9)
    np.testing.assert_allclose(deflection, metrics["deflection_rms_corners"], rtol=1e-9)
    np.testing.assert_allclose(tyre, metrics["dynamic_tyre_load_rms_corners"], rtol=1e-9)
    # a half car has no roll and no third and fourth corner: its samples there are zero
    if kind == "half":
        assert not samples[0, ROLL].any() and not samples[0, TYRE + c :].any()
        assert not samples[0, DEFLECTION + c : TYRE].any()


def test_the_adjoint_is_the_central_difference_of_the_ride(ride):
    _, config, commanded = ride
    commands = _commands(config, 2)
    road_z, road_v = commanded.road_stages([SEED])
    start = np.zeros((1, commanded.start_size))
    start[0, :3] = 0.01, -0.002, 0.003  # off rest: heave, pitch, roll
    start[0, 14:] = 0.3
    samples, jac = commanded.run(commands, start, road_z, road_v)
    weights = np.random.default_rng(5).standard_normal(samples.shape)
    grad = commanded.gradient(jac, weights)

    def value(c: np.ndarray) -> float:
        return float(np.sum(weights * commanded.run(c, start, road_z, road_v)[0]))

    step = 1e-5
    for period, corner in [(0, 0), (17, config.corners - 1), (60, 1), (99, 0)]:
        up, down = commands.copy(), commands.copy()
        up[0, period, corner] += step
        down[0, period, corner] -= step
        numeric = (value(up) - value(down)) / (2 * step)
        # the stage derivatives are forward differences: agreement to 0.1 %, not to rounding
        assert grad[0, period, corner] == pytest.approx(numeric, rel=1e-3, abs=1e-6)


def test_shapes_are_checked(ride):
    _, config, commanded = ride
    road_z, road_v = commanded.road_stages([SEED])
    good = np.zeros((1, config.max_steps, config.corners))
    with pytest.raises(ValueError, match="commands must have shape"):
        commanded.run(good[..., :1], np.zeros((1, commanded.start_size)), road_z, road_v)
    with pytest.raises(ValueError, match="start must have shape"):
        commanded.run(good, np.zeros((1, 3)), road_z, road_v)
    with pytest.raises(ValueError, match="weights must have the samples' shape"):
        _, jac = commanded.run(good, np.zeros((1, commanded.start_size)), road_z, road_v)
        commanded.gradient(jac, np.zeros((1, SAMPLE_SIZE - 1, jac.shape[1])))


def test_a_damper_with_internal_states_is_refused():
    with pytest.raises(ValueError, match="needs a damper without internal states"):
        BodyCommandedRide(make_body_config("full", damper="lugre", **ROAD))


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["half", "full"])
def test_the_parallel_ride_is_the_serial_one(kind):
    """The kernel of many roads (numba's parallel loop over the cars) gives each car the
    serial kernel's samples and derivatives, bit for bit."""
    config = make_body_config(kind, **ROAD)
    serial, parallel = BodyCommandedRide(config, parallel=False), BodyCommandedRide(config)
    commands = np.concatenate([_commands(config, 1), _commands(config, 2)])
    road_z, road_v = serial.road_stages([SEED, SEED + 1])
    start = np.zeros((2, serial.start_size))
    for got, expected in zip(parallel.run(commands, start, road_z, road_v),
                             serial.run(commands, start, road_z, road_v), strict=True):  # fmt: skip
        np.testing.assert_array_equal(got, expected)
