"""The body MPC against python-control's discrete LQR (without constraints its first planned
forces are the discrete LQR's), against a backward recursion written here with a known road
ahead of every wheel, with a one-period horizon against the LQR's forces clipped to the bands;
its preview road against the road's own."""

from __future__ import annotations

import control
import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401 - registers the environments
from mr_suspension_env.controllers import BodyMPC
from mr_suspension_env.controllers.corners import DISCOUNT
from mr_suspension_env.roads import BumpRoad
from mr_suspension_env.vehicle import full_car, half_car


def _env(kind: str = "full", cars: int = 4, **kwargs):
    return gym.make_vec(f"MR{kind.capitalize()}Car-v0", num_envs=cars,
                        vectorization_mode="vector_entry_point", observation="kalman-body",
                        **kwargs)  # fmt: skip


def _discrete(mpc: BodyMPC):
    """The ZOH discretisation of the MPC's plant (forces, then road velocities) and its cost
    per period."""
    dt, plant = mpc.config.control_period, mpc.design
    size, n = plant.b.shape
    model = half_car if n == 2 else full_car
    linear = model.linear_state_space(mpc.config.vehicle)[1][:, n:]  # the road velocities'
    road = np.vstack([linear, np.zeros((size - linear.shape[0], n))])
    a = plant.a - DISCOUNT * np.eye(size)  # as the design's
    system = control.c2d(control.ss(a, np.hstack([plant.b, road]), np.eye(size), 0.0), dt)
    b, e = system.B[:, :n], system.B[:, n:]
    return system.A, b, e, plant.q * dt, plant.n * dt, plant.r * dt


def _states(mpc: BodyMPC, cars: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    n = mpc.config.corners
    lin = 3 * n + (2 if n == 2 else 3)
    # deflections of 1 cm, rates and tyre deflections of 5 cm/s and 5 mm, and the weighting
    # filters' states (scipy's canonical form: integrals of the signal) of 1e-7
    scale = np.r_[np.full(n, 0.01), np.full(lin - n, 0.02), np.full(len(mpc.design.a) - lin, 1e-7)]
    return rng.normal(size=(cars, scale.size)) * scale


@pytest.mark.parametrize("kind", ["half", "full"])
def test_unconstrained_body_mpc_plans_the_discrete_lqrs_forces(kind):
    mpc = BodyMPC(_env(kind), horizon=0.1)
    x = _states(mpc, 4)
    a, b, _, q, n, r = _discrete(mpc)
    gain, _, _ = control.dlqr(a, b, q, r, n)
    expected = -(x @ np.asarray(gain).T)
    free = np.full((4, mpc.steps, mpc.config.corners), np.inf)
    planned = mpc.plan(x, -free, free)[:, 0]
    np.testing.assert_allclose(planned, expected, rtol=1e-4, atol=1e-3 * np.abs(expected).max())


def test_unconstrained_preview_body_mpc_is_the_finite_horizon_optimum():
    """The first forces of the finite-horizon problem with the road velocities under every
    wheel known, by the backward Riccati recursion of an LQ problem with a known disturbance
    (value x' P_k x + 2 p_k' x), independent of the MPC's condensed QP."""
    mpc = BodyMPC(_env(preview=True), horizon=0.15, preview=True)
    x = _states(mpc, 3)
    road = np.random.default_rng(1).normal(0.0, 0.2, (3, mpc.steps, mpc.config.corners))
    free = np.full(road.shape, np.inf)
    planned = mpc.plan(x, -free, free, road)[:, 0]
    a, b, e, q, n, r = _discrete(mpc)
    terminal = control.dlqr(a, b, q, r, n)[1]
    for x0, w, got in zip(x, road, planned, strict=True):
        p_mat, p_vec = terminal, np.zeros((len(x0), 1))
        for k in range(mpc.steps - 1, -1, -1):
            ahead = p_mat @ e @ w[k][:, None] + p_vec
            quu, qux = r + b.T @ p_mat @ b, n.T + b.T @ p_mat @ a
            gain, feed = np.linalg.solve(quu, qux), np.linalg.solve(quu, b.T @ ahead)
            first = -(gain @ x0[:, None] + feed)[:, 0]
            p_vec = a.T @ ahead - qux.T @ feed
            p_mat = q + a.T @ p_mat @ a - qux.T @ gain
        np.testing.assert_allclose(got, first, rtol=1e-4, atol=1e-3 * np.abs(first).max())


def test_a_one_period_body_mpc_clips_the_lqr_forces_to_the_bands():
    """With one period the problem is the LQR's quadratic in the forces, whose Hessian is
    not diagonal across the dampers: the box-constrained optimum is checked against a dense
    projected-gradient solution of the same QP, and each force lies in its band."""
    mpc = BodyMPC(_env(), horizon=0.01)
    x = _states(mpc, 2)
    hessian, linear = mpc.qp.hessian, x @ mpc.qp.linear.T  # kN
    unconstrained = -np.linalg.solve(hessian, linear.T).T
    lower = unconstrained - np.array([[0.1, -0.2, 0.1, 0.3], [0.3, 0.1, -0.1, 0.1]])
    upper = lower + 0.2
    planned = mpc.plan(x, 1e3 * lower[:, None], 1e3 * upper[:, None])[:, 0] / 1e3
    step = 1 / np.linalg.eigvalsh(hessian).max()
    for car in range(2):
        u = np.clip(unconstrained[car], lower[car], upper[car])
        for _ in range(20000):
            u = np.clip(u - step * (hessian @ u + linear[car]), lower[car], upper[car])
        np.testing.assert_allclose(planned[car], u, atol=1e-4)  # kN
        inside = (lower[car] - 1e-6 <= planned[car]) & (planned[car] <= upper[car] + 1e-6)
        assert inside.all()


def test_the_preview_road_is_the_roads_mean_velocity_under_each_wheel():
    """A bump on the full car at 10 m/s, the preview sensor noiseless: the road velocity of
    each period under each wheel is the bump profile's rise over the period, at the wheel's
    place (the rear wheels a wheelbase behind)."""
    bump = BumpRoad(speed=10.0)
    env = _env(cars=2, road=bump, preview={"noise": 0.0, "points": 51, "horizon": 0.5})
    mpc = BodyMPC(env, horizon=0.3, preview=True)
    obs, _ = env.reset(seed=0)
    for _ in range(40):
        obs, *_ = env.step(np.zeros((2, 4)))
    road = mpc.road_ahead(obs * mpc.scales)
    behind = np.repeat([0.0, mpc.config.axles.wheelbase], 2)
    t = 0.4 + 0.01 * np.arange(mpc.steps + 1)
    elevation = bump.profile(10.0 * t[:, None] - behind)[0]  # level before the bump
    expected = np.diff(elevation, axis=0) / 0.01
    np.testing.assert_allclose(road, np.broadcast_to(expected, road.shape), atol=2e-3)
    assert np.abs(expected).max() > 0.1  # the bump lies in the horizon


def test_body_mpc_refusals():
    with pytest.raises(ValueError, match="preview=True"):
        BodyMPC(_env(), preview=True)
    with pytest.raises(ValueError, match="horizon"):
        BodyMPC(_env(), horizon=0.001)
    mpc = BodyMPC(_env(cars=2))
    with pytest.raises(ValueError, match="shape"):
        mpc.plan(_states(mpc, 2), np.zeros((2, 10)), np.zeros((2, 10)))
