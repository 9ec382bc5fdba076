"""The MPC against python-control's discrete LQR: without constraints its first planned force
is the discrete LQR's (the horizon ends in the LQR's cost-to-go), with a known road ahead it
is the finite-horizon optimum of a dynamic-programming recursion written here, and with a
one-period horizon the constrained force is the LQR's clipped to the band (a strictly convex
scalar problem). The preview's road over the horizon is the road's own. The plant's road
input is ``linear_state_space``'s, whose road response tests/envs/test_physics.py checks
against the environment."""

from __future__ import annotations

import control
import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401
from mr_suspension_env.controllers import MPC
from mr_suspension_env.controllers.base import Readings
from mr_suspension_env.engine.inverse import compiled_force
from mr_suspension_env.vehicle import linear_state_space


def _discrete_lqr_force(mpc: MPC, state: np.ndarray) -> np.ndarray:
    """-K x [N] with K of control.dlqr on the ZOH discretisation of the MPC's plant and cost."""
    dt = mpc.config.control_period
    plant = mpc.design
    size = plant.a.shape[0]
    system = control.c2d(control.ss(plant.a, plant.b, np.eye(size), np.zeros((size, 1))), dt)
    gain, _, _ = control.dlqr(system.A, system.B, plant.q * dt, plant.r * dt, plant.n * dt)
    return -(state @ np.asarray(gain).T)[:, 0]


def _states(mpc: MPC, cars: int) -> np.ndarray:
    """Plausible states: deflection, velocities and tyre deflection of mm and cm/s, Wk
    states of the size of a body acceleration of 1 m/s^2."""
    rng = np.random.default_rng(0)
    scale = np.r_[0.01, 0.1, 0.002, 0.3, np.full(mpc.design.a.shape[0] - 4, 0.05)]
    return rng.normal(size=(cars, scale.size)) * scale


@pytest.mark.parametrize("shaped", [True, False])
def test_unconstrained_mpc_plans_the_discrete_lqr_force(shaped: bool) -> None:
    env = gym.make_vec("MRQuarterCar-v0", num_envs=6, vectorization_mode="vector_entry_point",
                       observation="kalman")  # fmt: skip
    mpc = MPC(env, horizon=0.15, shaped=shaped)
    x = _states(mpc, 6)
    free = np.full((6, mpc.steps), np.inf)
    planned = mpc.plan(x, -free, free)[:, 0]
    expected = _discrete_lqr_force(mpc, x)
    np.testing.assert_allclose(planned, expected, rtol=1e-4, atol=1e-3 * np.abs(expected).max())
    fewer = mpc.plan(x[:3], -free[:3], free[:3])[:, 0]  # a new problem
    np.testing.assert_allclose(fewer, expected[:3], rtol=1e-4, atol=1e-3 * np.abs(expected).max())


def test_a_one_period_mpc_clips_the_lqr_force_to_the_band() -> None:
    env = gym.make_vec("MRQuarterCar-v0", num_envs=6, vectorization_mode="vector_entry_point",
                       observation="kalman")  # fmt: skip
    mpc = MPC(env, horizon=0.01)
    x = _states(mpc, 6)
    free = _discrete_lqr_force(mpc, x)
    # the band: around the LQR force for cars 0 and 5, above it for 1 and 3, below for 2 and 4
    lower = free + np.r_[-100.0, 100.0, -300.0, 100.0, -300.0, -100.0]
    upper = free + np.r_[100.0, 300.0, -100.0, 300.0, -100.0, 100.0]
    planned = mpc.plan(x, lower[:, None], upper[:, None])[:, 0]
    np.testing.assert_allclose(planned, np.clip(free, lower, upper), rtol=1e-5, atol=0.5)


def test_a_horizon_shorter_than_a_period_is_refused() -> None:
    env = gym.make("MRQuarterCar-v0", observation="kalman")
    with pytest.raises(ValueError, match="horizon"):
        MPC(env, horizon=0.001)


def _preview_optimum(mpc: MPC, state: np.ndarray, road: np.ndarray) -> np.ndarray:
    """The first force [N] of the unconstrained finite-horizon problem with the road
    velocities ``road`` (cars, H) known, by the backward Riccati recursion of an LQ problem
    with a known disturbance (value x' P_k x + 2 p_k' x): independent of the MPC's condensed
    QP."""
    dt, plant = mpc.config.control_period, mpc.design
    size = plant.a.shape[0]
    e = np.zeros((size, 1))
    e[:4, 0] = linear_state_space(mpc.vehicle, 0.0)[1][:, 1]
    system = control.c2d(control.ss(plant.a, np.hstack([plant.b, e]), np.eye(size), 0.0), dt)
    a, b, e = system.A, system.B[:, :1], system.B[:, 1:]
    q, n, r = plant.q * dt, plant.n * dt, plant.r * dt
    terminal = control.dlqr(a, b, q, r, n)[1]
    out = []
    for x0, w in zip(state, road, strict=True):
        p_mat, p_vec = terminal, np.zeros((size, 1))
        for k in range(mpc.steps - 1, -1, -1):
            ahead = p_mat @ e * w[k] + p_vec
            quu = r + b.T @ p_mat @ b
            qux = n.T + b.T @ p_mat @ a
            qu = b.T @ ahead
            gain, feed = np.linalg.solve(quu, qux), np.linalg.solve(quu, qu)
            if k == 0:
                out.append(float(-(gain @ x0[:, None] + feed)[0, 0]))
            p_vec = a.T @ ahead - qux.T @ feed
            p_mat = q + a.T @ p_mat @ a - qux.T @ gain
    return np.array(out)


def test_unconstrained_preview_mpc_is_the_finite_horizon_optimum() -> None:
    env = gym.make_vec("MRQuarterCar-v0", num_envs=4, vectorization_mode="vector_entry_point",
                       observation="kalman", preview=True)  # fmt: skip
    mpc = MPC(env, horizon=0.2, preview=True)
    x = _states(mpc, 4)
    road = np.random.default_rng(1).normal(0.0, 0.2, (4, mpc.steps))  # m/s
    free = np.full((4, mpc.steps), np.inf)
    planned = mpc.plan(x, -free, free, road)[:, 0]
    expected = _preview_optimum(mpc, x, road)
    np.testing.assert_allclose(planned, expected, rtol=1e-4, atol=1e-3 * np.abs(expected).max())


def test_the_preview_road_is_the_roads_mean_velocity_over_each_period() -> None:
    env = gym.make_vec("MRQuarterCar-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       observation="kalman", road="sine", road_kwargs={"frequency": 0.5},
                       preview={"noise": 0.0, "points": 51})  # fmt: skip
    mpc = MPC(env, horizon=0.3, preview=True)
    obs, _ = env.reset(seed=0)
    for _ in range(7):
        obs, *_ = env.step(np.zeros((2, 1)))
    road = mpc.road_ahead(Readings(obs, mpc.names, mpc.scales))
    t = 0.07 + 0.01 * np.arange(mpc.steps + 1)
    elevation = 0.01 * np.sin(2 * np.pi * 0.5 * t)  # the sine road's default amplitude
    np.testing.assert_allclose(road, np.tile(np.diff(elevation) / 0.01, (2, 1)), atol=1e-5)


def test_preview_without_the_sensor_is_refused() -> None:
    env = gym.make("MRQuarterCar-v0", observation="kalman")
    with pytest.raises(ValueError, match="preview=True"):
        MPC(env, preview=True)


def test_the_horizon_prediction_is_the_discrete_plant_stepped() -> None:
    env = gym.make("MRQuarterCar-v0", observation="kalman")
    mpc = MPC(env, horizon=0.05)
    dt, plant = mpc.config.control_period, mpc.design
    size = plant.a.shape[0]
    e = np.zeros((size, 1))
    e[:4, 0] = linear_state_space(mpc.vehicle, 0.0)[1][:, 1]
    system = control.c2d(control.ss(plant.a, np.hstack([plant.b, e]), np.eye(size), 0.0), dt)
    rng = np.random.default_rng(2)
    x0 = _states(mpc, 1)
    forces = rng.normal(0.0, 500.0, (1, mpc.steps))  # N
    road = rng.normal(0.0, 0.2, (1, mpc.steps))  # m/s
    path = mpc.qp.predict(x0, forces / 1e3, road)[0]
    x = x0[0]
    for k in range(mpc.steps):
        np.testing.assert_allclose(path[k], x, rtol=1e-9, atol=1e-12)
        x = system.A @ x + system.B @ np.array([forces[0, k], road[0, k]])
    np.testing.assert_allclose(path[-1], x, rtol=1e-9, atol=1e-12)


def test_an_unknown_band_is_refused() -> None:
    env = gym.make("MRQuarterCar-v0", observation="kalman")
    with pytest.raises(ValueError, match=r"band must be one of \['present', 'predicted'\]"):
        MPC(env, band="future")


def test_the_predicted_band_plans_within_the_damper_band_along_the_plan() -> None:
    env = gym.make_vec("MRQuarterCar-v0", num_envs=3, vectorization_mode="vector_entry_point",
                       observation="kalman")  # fmt: skip
    obs, _ = env.reset(seed=2)
    for _ in range(20):
        obs, *_ = env.step(np.zeros((3, 1), dtype=np.float32))
    x = Readings(obs, *(MPC(env).names, MPC(env).scales))
    one = {"horizon": 0.01}  # one period: no later band to predict, the same plan (to OSQP's
    # tolerance: the later solves start from the first's solution)
    present, predicted = MPC(env, **one), MPC(env, band="predicted", **one)
    np.testing.assert_allclose(present.desired_force(x), predicted.desired_force(x), rtol=1e-6)
    mpc = MPC(env, band="predicted")
    planned = []
    original = mpc.plan
    mpc.plan = lambda *args: planned.append((args, original(*args))) or planned[-1][1]
    mpc.desired_force(x)
    assert mpc.solves == 3
    # the last plan's bands are the damper's at the motion the second plan predicts
    (state, lower, upper, road), _ = planned[-1]
    path = mpc.qp.predict(state, planned[1][1] / 1e3, road)[:, 1 : mpc.steps]
    d, v = mpc.ratio * path[..., 0], mpc.ratio * (path[..., 1] - path[..., 3])
    forces = compiled_force(mpc.damper)
    both = forces(d.ravel(), v.ravel(), np.tile([0.0, 0.8], (d.size, 1)), None)
    np.testing.assert_allclose(lower[:, 1:].ravel(), both.min(axis=1))
    np.testing.assert_allclose(upper[:, 1:].ravel(), both.max(axis=1))


def test_plan_refuses_bands_of_the_wrong_shape() -> None:
    env = gym.make("MRQuarterCar-v0", observation="kalman")
    mpc = MPC(env)
    x = _states(mpc, 2)
    with pytest.raises(ValueError, match=r"lower must have shape \(cars, horizon periods\)"):
        mpc.plan(x, np.zeros(2), np.ones(2))
