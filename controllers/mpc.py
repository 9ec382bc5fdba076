"""Model-predictive control of the semi-active damper, on the LQR's linear model and cost.

The plant, its states and the quadratic cost are the LQR's (:mod:`mr_suspension_env.
controllers.lqr`, Wk-shaped by default): the linear quarter car with the whole damper force F
[N, damper axis] as its input, discretised with a zero-order hold at the control period. At
every period the controller plans the forces F_0 ... F_{H-1} over a horizon of H periods that
minimise

    sum_k (x_k' Q x_k + 2 x_k' N F_k + F_k' R F_k) dt + x_H' P x_H

with x_0 the present state, the road held still over the horizon (no preview: its best guess
of a random road's velocity is zero), and P the infinite-horizon cost-to-go of the discrete
LQR (so that without constraints the first planned force is the discrete LQR's, exactly).
Every planned force lies in the band the damper can give at the present damper motion,
between its forces at the least and the largest current (the compiled force, sliding state):
the semi-active constraint, held over the horizon. The first force reaches the damper through
the inverse damper model, as the continuous LQR's does.

The quadratic programs of all cars are solved in one call of OSQP (the block-diagonal problem
of the batch, set up once and warm-started from the previous period's solution; its wall
time is counted in :attr:`MPC.solve_seconds`). OSQP comes with the ``control`` extra, as
python-control does.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from scipy import sparse

from mr_suspension_env.controllers.base import Readings
from mr_suspension_env.controllers.lqr import LQR
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.inverse import compiled_force

#: OSQP's tolerances: absolute on the scaled forces [kN], relative.
TOLERANCE = 1e-6


class MPC(LQR):
    """Model-predictive control over ``horizon`` [s] (see the module docstring); the weights
    are the LQR's (left out: the continuous LQR's tuned ones)."""

    def __init__(
        self,
        env: Any,
        horizon: float = 0.1,
        deflection: float | None = None,
        tyre_load: float | None = None,
        force: float | None = None,
        shaped: bool = True,
    ) -> None:
        self.horizon = float(horizon)
        super().__init__(env, deflection, tyre_load, force, shaped, mapping="continuous")
        dt = self.config.control_period
        self.steps = round(horizon / dt) if math.isfinite(horizon) else 0
        if self.steps < 1:
            raise ValueError(f"horizon must be at least one control period ({dt} s); got {horizon}")
        import osqp  # the control extra's; missing, fail here rather than in the first period

        self._osqp = osqp
        self.hessian, self.linear = _condensed(self.design, dt, self.steps)
        self._solver: Any = None
        self._solver_cars = 0
        #: Wall time [s] spent in OSQP and the number of its calls (one a period), so far.
        self.solve_seconds, self.solves = 0.0, 0

    def reset(self) -> None:
        super().reset()
        self._solver = None

    def plan(self, state: FloatArray, lower: FloatArray, upper: FloatArray) -> FloatArray:
        """The planned forces [N] (cars, H) from the states (cars, n) within the bands [lower,
        upper] [N] (cars,) held over the horizon."""
        cars, h = state.shape[0], self.steps
        q = (state @ self.linear.T).ravel()  # kN-scaled, per car
        lo = np.repeat(lower / 1e3, h)
        hi = np.repeat(upper / 1e3, h)
        if self._solver is None or self._solver_cars != cars:
            hessian = sparse.kron(sparse.identity(cars), sparse.csc_matrix(self.hessian))
            solver = self._osqp.OSQP()
            solver.setup(
                sparse.triu(hessian, format="csc"), q, sparse.identity(cars * h, format="csc"),
                lo, hi, eps_abs=TOLERANCE, eps_rel=TOLERANCE, verbose=False,
            )  # fmt: skip
            self._solver, self._solver_cars = solver, cars
        else:
            self._solver.update(q=q, l=lo, u=hi)
        start = time.perf_counter()
        result = self._solver.solve(raise_error=False)  # the status is checked below
        self.solve_seconds += time.perf_counter() - start
        self.solves += 1
        status = self._osqp.SolverStatus
        done = (status.OSQP_SOLVED, status.OSQP_SOLVED_INACCURATE, status.OSQP_MAX_ITER_REACHED,
                status.OSQP_TIME_LIMIT_REACHED)  # fmt: skip
        if result.info.status_val not in done:  # the box is never empty: a solver failure
            raise RuntimeError(f"OSQP could not solve the MPC problem: {result.info.status}")
        # an iterate stopped early may stray from the box by the solver's tolerance
        return 1e3 * np.clip(result.x, lo, hi).reshape(cars, h)

    def desired_force(self, x: Readings) -> FloatArray:
        """The first planned force [N, damper axis] of each car."""
        state = self.state(x)
        d, v = self.damper_motion(x)
        forces = compiled_force(self.damper)
        ends = np.ascontiguousarray(np.broadcast_to([self.lo, self.hi], (d.size, 2)))
        band = forces(d, v, ends, None)
        return self.plan(state, band.min(axis=1), band.max(axis=1))[:, 0]

    def parameters(self) -> dict[str, Any]:
        return {"horizon": self.horizon, **self.weights, "shaped": self.shaped}


def _condensed(design, dt: float, steps: int) -> tuple[FloatArray, FloatArray]:
    """The QP of the horizon in the forces u [kN]: cost u' H u / 2 + (L x_0)' u + const, as
    (H, L), from the ZOH discretisation of the LQR's plant, its cost summed period by period
    (Q dt, N dt, R dt) and the discrete LQR's cost-to-go at the horizon's end."""
    import control

    system = control.c2d(control.ss(design.a, design.b, np.eye(design.a.shape[0]), 0.0), dt)
    a, b = np.asarray(system.A), np.asarray(system.B) * 1e3  # per kN
    q, n, r = design.q * dt, design.n * dt * 1e3, design.r * dt * 1e6
    _, terminal, _ = control.dlqr(a, b, q, r, n)
    size = a.shape[0]
    # x_k = A^k x_0 + sum_j A^(k-1-j) B u_j for k = 0 ... steps
    powers = [np.linalg.matrix_power(a, k) for k in range(steps + 1)]
    free = np.vstack(powers)  # (steps + 1) n x n
    forced = np.zeros(((steps + 1) * size, steps))
    for k in range(1, steps + 1):
        for j in range(k):
            forced[k * size : (k + 1) * size, j] = (powers[k - 1 - j] @ b)[:, 0]
    weight = np.kron(np.eye(steps + 1), q)
    weight[-size:, -size:] = terminal
    cross = np.zeros(((steps + 1) * size, steps))
    for k in range(steps):
        cross[k * size : (k + 1) * size, k] = n[:, 0]
    hessian = 2 * (forced.T @ weight @ forced + forced.T @ cross + cross.T @ forced
                   + float(r[0, 0]) * np.eye(steps))  # fmt: skip
    linear = 2 * (forced.T @ weight @ free + cross.T @ free)
    return hessian, linear
