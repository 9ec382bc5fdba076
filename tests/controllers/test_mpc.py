"""The MPC against python-control's discrete LQR: without constraints its first planned force
is the discrete LQR's (the horizon ends in the LQR's cost-to-go), and with a one-period
horizon the constrained force is the LQR's clipped to the band (a strictly convex scalar
problem)."""

from __future__ import annotations

import control
import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401
from mr_suspension_env.controllers import MPC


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
    planned = mpc.plan(x, np.full(6, -np.inf), np.full(6, np.inf))[:, 0]
    expected = _discrete_lqr_force(mpc, x)
    np.testing.assert_allclose(planned, expected, rtol=1e-4, atol=1e-3 * np.abs(expected).max())
    fewer = mpc.plan(x[:3], np.full(3, -np.inf), np.full(3, np.inf))[:, 0]  # a new problem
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
    planned = mpc.plan(x, lower, upper)[:, 0]
    np.testing.assert_allclose(planned, np.clip(free, lower, upper), rtol=1e-5, atol=0.5)


def test_a_horizon_shorter_than_a_period_is_refused() -> None:
    env = gym.make("MRQuarterCar-v0", observation="kalman")
    with pytest.raises(ValueError, match="horizon"):
        MPC(env, horizon=0.001)
