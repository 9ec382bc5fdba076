"""The half and full car's nonlinear MPC and the wheelbase preview: the state a plan starts
from against the environment's true state, a plan's prediction against the environment
driving it, the rear wheels' estimated road against the road the engine drives, and the
options refused."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401 - registers the environments
from mr_suspension_env.controllers import BodyMPC, BodyNMPC
from mr_suspension_env.controllers.body_commanded import BodyCommandedRide
from mr_suspension_env.controllers.road_ahead import exact_preview
from mr_suspension_env.controllers.wheelbase import WheelbaseRoad
from mr_suspension_env.engine.body_adjoint import SEAT
from mr_suspension_env.envs.body_spec import make_body_config, observation_names

ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0, "episode_length": 2.0}
IDS = {"half": "MRHalfCar-v0", "full": "MRFullCar-v0"}


def _env(kind: str = "full", **kwargs):
    return gym.make(IDS[kind], **{**ROAD, **kwargs})


@pytest.mark.parametrize("kind", ["half", "full"])
def test_the_start_of_a_plan_is_the_true_state(kind):
    """On the true state and a noiseless preview, the body's coordinates fitted over the
    wheels' roads are the environment's state."""
    env = _env(kind, observation="privileged", preview={"noise": 0.0})
    obs, _ = env.reset(seed=7)
    controller = BodyNMPC(env, horizon=0.1, replan=0.1)
    controller.predict(obs)  # from the reset on: the road memory learns every period
    rng = np.random.default_rng(0)
    for k in range(40):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, *_ = env.step(action)
        if k < 39:
            controller.predict(obs)
    values = obs[None] * controller.scales
    controller._learn(values)  # this period's readings, as predict takes them before a plan
    start, _, _ = controller.situation(values, np.array([0]))
    np.testing.assert_allclose(start[0, :14], env.unwrapped.batch.x[0], rtol=0, atol=1e-9)


def test_a_plan_predicts_the_ride_the_environment_drives():
    """The plan's model is the engine's: on the true state and the exact road (noiseless
    readings at every RK4 stage), the seat acceleration the plan predicts for its periods is
    the environment's."""
    config = make_body_config("full", **ROAD)
    spec = exact_preview(0.2, config)
    env = _env(observation="privileged", preview=spec)
    obs, _ = env.reset(seed=3)
    controller = BodyNMPC(env, horizon=0.2, replan=0.1, iterations=5)
    for _ in range(30):  # off rest: some periods of the controller's own driving
        obs, *_ = env.step(controller.predict(obs)[0])
    values = obs[None] * controller.scales
    start, road_z, road_v = controller.situation(values, np.array([0]))
    plan = controller.plan(start, road_z, road_v, np.array([0]))
    samples, _ = controller.ride.run(plan[:, :10], start, road_z[:, :50], road_v[:, :50])
    seat = []
    for k in range(10):
        obs, _, _, _, info = env.step(plan[0, k].astype(np.float32) / 0.4 - 1.0)
        seat.append(info["seat_acceleration"])
    # the ride's sample at the start of each period's first step is the period's start
    predicted = samples[0, SEAT, controller.ride.substeps :: controller.ride.substeps]
    np.testing.assert_allclose(predicted, seat[:-1], rtol=0, atol=2e-3 * np.abs(seat).max())


def test_the_rear_wheels_estimated_road_is_the_front_wheels_road_a_wheelbase_later():
    """Fed the true tyre deflections, wheel velocities and accelerations, the wheelbase
    estimate's rear-wheel road velocities over the coming periods are the engine's mean road
    velocities there (within the corrected trapezoid's error), for the periods within the
    delay (140 ms = 14 periods at 20 m/s), and held (0) beyond."""
    env = _env(observation="privileged")
    obs, _ = env.reset(seed=11)
    config = env.unwrapped.config
    estimate = WheelbaseRoad(config, 1)
    entries = observation_names(config)
    names = [name for name, _, _ in entries]
    scales = np.array([scale for _, _, scale in entries])
    cols = {key: [names.index(f"{c}_{key}") for c in config.corner_names]
            for key in ("wheel_velocity", "tyre_deflection", "wheel_acceleration")}  # fmt: skip
    steps = 100
    for k in range(steps):
        row = np.asarray(obs, dtype=float) * scales
        estimate.add(*(row[None, cols[key]] for key in cols))
        if k < steps - 1:
            obs, *_ = env.step(np.full(4, -1.0, dtype=np.float32))
    ahead = estimate.velocities(np.array([0]), 20)[0]
    ride = BodyCommandedRide(config)
    road_z, _ = ride.road_stages([11])
    z = road_z[0, :: ride.substeps, 0]  # each period's start, every wheel
    now = steps - 1
    truth = (z[now + 1 : now + 15] - z[now : now + 14]) / config.control_period
    np.testing.assert_allclose(ahead[:14, 2:], truth[:, 2:], rtol=0,
                               atol=0.03 * np.abs(truth[:, 2:]).max())  # fmt: skip
    assert not ahead[:, :2].any() and not ahead[15:].any()  # the front wheels and beyond


@pytest.mark.parametrize("options, message", [
    ({"preview": "ahead"}, "preview must be False, True"),
    ({"preview": True}, "reads the road-preview sensor"),
    ({"horizon": 0.0, "preview": False}, "horizon must be a finite time"),
    ({"iterations": 0, "preview": False}, "iterations must be a whole number"),
])  # fmt: skip
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        BodyNMPC(_env(observation="kalman-body"), **options)


def test_the_nmpc_needs_the_state():
    with pytest.raises(ValueError, match="observation one of"):
        BodyNMPC(_env(observation="sensors"), preview=False)


def test_body_mpc_feeds_the_wheelbase_estimate_the_front_corners_readings():
    """Without a look-ahead sensor, BodyMPC's wheelbase estimate is the one fed the
    observation's estimated wheel velocities, tyre deflections and measured wheel
    accelerations by name."""
    env = _env(observation="kalman-body")
    config = env.unwrapped.config
    entries = observation_names(config)
    names = [name for name, _, _ in entries]
    scales = np.array([scale for _, _, scale in entries])
    keys = ("wheel_velocity", "tyre_deflection", "measured_wheel_acceleration")
    cols = [[names.index(f"{c}_{key}") for c in config.corner_names] for key in keys]
    obs, _ = env.reset(seed=1)
    mpc = BodyMPC(env, preview="wheelbase")
    direct = WheelbaseRoad(config, 1)
    for _ in range(30):
        action, _ = mpc.predict(obs)
        row = obs * scales
        direct.add(*(row[None, c] for c in cols))
        obs, *_ = env.step(action)
    np.testing.assert_array_equal(mpc._wheelbase.velocities(np.array([0]), mpc.steps),
                                  direct.velocities(np.array([0]), mpc.steps))  # fmt: skip
    assert np.abs(direct.velocities(np.array([0]), mpc.steps)[0, :, 2:]).max() > 0.0
    with pytest.raises(ValueError, match="preview must be False, True"):
        BodyMPC(env, preview="front")
