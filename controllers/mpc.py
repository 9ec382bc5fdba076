"""Model-predictive control of the semi-active damper, on the LQR's linear model and cost.

The plant, its states and the quadratic cost are the LQR's (:mod:`mr_suspension_env.
controllers.lqr`, Wk-shaped by default): the linear quarter car with the whole damper force F
[N, damper axis] and the road's vertical velocity as its inputs, discretised with a zero-order
hold at the control period. At every period the controller plans the forces F_0 ... F_{H-1}
over a horizon of H periods that minimise

    sum_k (x_k' Q x_k + 2 x_k' N F_k + F_k' R F_k) dt + x_H' P x_H

with x_0 the present state and P the infinite-horizon cost-to-go of the discrete LQR (so that
without constraints and without road input the first planned force is the discrete LQR's,
exactly). The road over the horizon: without preview, held still (the best guess of a random
road's velocity is zero); with the road-preview sensor (``preview``: the environment's
``preview`` option), the mean road velocity of each period of the horizon from the readings
ahead, interpolated linearly between them (zero beyond the sensor's horizon).
Every planned force lies in the band the damper can give, between its forces at the least
and the largest current (the compiled force, sliding state): the semi-active constraint. The
band is the one at the present damper motion over the whole horizon (``band="present"``) or,
with ``band="predicted"``, each later period's band at the damper motion the previous plan
predicts (:data:`BANDS`). The first force reaches the damper through
the inverse damper model, as the continuous LQR's does.

The quadratic programs of all cars are solved in one call of OSQP (the block-diagonal problem
of the batch, set up once and warm-started from the previous period's solution; its wall
time is counted in :attr:`MPC.solve_seconds`). OSQP comes with the ``control`` extra, as
python-control does.
"""

from __future__ import annotations

import math
import time
from typing import Any, NamedTuple

import numpy as np
from scipy import sparse

from mr_suspension_env.controllers.base import Readings
from mr_suspension_env.controllers.lqr import LQR
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.inverse import compiled_force
from mr_suspension_env.vehicle import linear_state_space

#: OSQP's tolerances: absolute on the scaled forces [kN], relative.
TOLERANCE = 1e-6
#: The force bands of the horizon (``band``) and the plans solved for them each period:
#: "present", the band at the present damper motion for every period (one plan); "predicted",
#: each period's band at the damper motion the previous plan predicts (three plans, the first
#: with the present band).
BANDS = {"present": 1, "predicted": 3}


class MPC(LQR):
    """Model-predictive control over ``horizon`` [s] (see the module docstring); the weights
    are the LQR's (left out: the continuous LQR's tuned ones). ``preview=True`` reads the road
    ahead from the preview sensor's entries of the observation (the environment needs
    ``preview``); False plans with the road held still."""

    def __init__(
        self,
        env: Any,
        horizon: float = 0.1,
        deflection: float | None = None,
        tyre_load: float | None = None,
        force: float | None = None,
        shaped: bool = True,
        preview: bool = False,
        band: str = "present",
    ) -> None:
        if band not in BANDS:
            raise ValueError(f"band must be one of {list(BANDS)}; got {band!r}")
        self.horizon, self.preview, self.band = float(horizon), bool(preview), band
        super().__init__(env, deflection, tyre_load, force, shaped, mapping="continuous")
        dt = self.config.control_period
        self.steps = round(horizon / dt) if math.isfinite(horizon) else 0
        if self.steps < 1:
            raise ValueError(f"horizon must be at least one control period ({dt} s); got {horizon}")
        if self.preview and self.config.preview is None:
            raise ValueError(
                "MPC(preview=True) reads the road-preview sensor: make the environment with "
                "preview=True (or a PreviewSpec)"
            )
        self.qp = _condensed(self.design, self.vehicle, dt, self.steps)
        self.solver = BoxQP(self.qp.hessian)
        if self.preview:
            self._road_weights = period_velocities(self.config.preview, dt, self.steps)

    @property
    def solve_seconds(self) -> float:
        """Wall time [s] spent in OSQP so far."""
        return self.solver.solve_seconds

    @property
    def solves(self) -> int:
        """OSQP's calls so far: one a period, or one a plan with ``band="predicted"``."""
        return self.solver.solves

    def reset(self) -> None:
        super().reset()
        self.solver.reset()

    def plan(
        self,
        state: FloatArray,
        lower: FloatArray,
        upper: FloatArray,
        road: FloatArray | None = None,
    ) -> FloatArray:
        """The planned forces [N] (cars, H) from the states (cars, n) within the bands [lower,
        upper] [N] (cars, H) of the horizon's periods, with the road velocities [m/s] (cars,
        H) of those periods (None: zero)."""
        cars = state.shape[0]
        for name, value in (("lower", lower), ("upper", upper), ("road", road)):
            if value is not None and np.shape(value) != (cars, self.steps):
                raise ValueError(
                    f"{name} must have shape (cars, horizon periods) = {(cars, self.steps)}; "
                    f"got {np.shape(value)}"
                )
        q = state @ self.qp.linear.T  # kN-scaled, per car
        if road is not None:
            q += road @ self.qp.road_linear.T
        return 1e3 * self.solver.solve(q, lower / 1e3, upper / 1e3)

    def desired_force(self, x: Readings) -> FloatArray:
        """The first planned force [N, damper axis] of each car."""
        state = self.state(x)
        road = self.road_ahead(x) if self.preview else None
        d, v = self.damper_motion(x)
        lower, upper = (np.repeat(end[:, None], self.steps, axis=1) for end in self.bands(d, v))
        planned = self.plan(state, lower, upper, road)
        for _ in range(BANDS[self.band] - 1):
            # each later period's band at the damper motion along the last plan
            path = self.qp.predict(state, planned / 1e3, road)[:, 1 : self.steps]
            ahead = self.bands(
                self.ratio * path[..., 0], self.ratio * (path[..., 1] - path[..., 3])
            )
            lower[:, 1:], upper[:, 1:] = ahead
            planned = self.plan(state, lower, upper, road)
        return planned[:, 0]

    def bands(self, d: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The damper's force band at d [m] and v [m/s] (:func:`force_bands`)."""
        return force_bands(self.damper, d, v)

    def road_ahead(self, x: Readings) -> FloatArray:
        """(cars, H): the mean road velocity [m/s] of each period of the horizon, from the
        preview readings interpolated linearly in time (zero beyond the sensor's horizon)."""
        spec = self.config.preview
        readings = np.stack([x[f"road_ahead_{j}"] for j in range(spec.points)], axis=1)
        return readings @ self._road_weights.T

    def parameters(self) -> dict[str, Any]:
        return {"horizon": self.horizon, **self.weights, "shaped": self.shaped,
                "preview": self.preview, "band": self.band}  # fmt: skip


def force_bands(damper, d: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The least and largest force [N] (each the shape of d) ``damper`` gives at the
    displacements d [m] and velocities v [m/s] (the compiled force, sliding state)."""
    ends = np.ascontiguousarray(np.broadcast_to(damper.current_range, (d.size, 2)))
    flat = (np.ascontiguousarray(np.ravel(x)) for x in (d, v))
    band = compiled_force(damper)(*flat, ends, None)
    return band.min(axis=1).reshape(np.shape(d)), band.max(axis=1).reshape(np.shape(d))


def period_velocities(spec, dt: float, steps: int) -> FloatArray:
    """(H, points): the linear map from a wheel's preview readings (``spec``'s points) to the
    mean road velocity [m/s] of each of the horizon's H periods of ``dt``: the readings
    interpolated linearly in time, zero beyond the sensor's horizon."""
    edges = np.minimum(dt * np.arange(steps + 1), spec.horizon)
    at_edges = np.stack([np.interp(edges, spec.times, row) for row in np.eye(spec.points)])
    return np.diff(at_edges.T, axis=0) / dt


#: The largest linear term or finite bound the MPC hands OSQP (its infinity is 1e30).
LARGEST = 1e20


class BoxQP:
    """The horizon's QP of a batch of cars as one OSQP problem: for each car the least
    u' H u / 2 + q' u over lo <= u <= hi, the cars' problems one block-diagonal problem, set up
    for a batch size once and then updated and warm-started from the previous solution.
    OSQP comes with the ``control`` extra."""

    def __init__(self, hessian: FloatArray) -> None:
        import osqp  # missing, fail here rather than in the first period

        self._osqp, self.hessian = osqp, hessian
        self._solver: Any = None
        self._cars = 0
        #: wall time [s] spent in OSQP and the number of its calls, so far
        self.solve_seconds, self.solves = 0.0, 0

    def reset(self) -> None:
        self._solver = None

    def solve(self, q: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
        """The minimisers (cars, v) for each car's linear term q and box [lo, hi] (cars, v)."""
        cars = q.shape[0]
        q, lo, hi = q.ravel(), lo.ravel(), hi.ravel()
        # OSQP takes 1e30 for infinity and refuses crossed bounds with a bare exception: data
        # this large come only from observations far outside what a car does
        bounds = np.abs(np.concatenate([lo, hi]))
        largest = max(np.max(np.abs(q)), np.max(bounds[np.isfinite(bounds)], initial=0.0))
        if not (largest < LARGEST and np.all(lo <= hi)):  # an infinite bound is no bound
            raise ValueError(f"the MPC's problem for these observations has data of {largest:.3g} "
                             f"(at most {LARGEST:g}): the observations are far outside what the "
                             "car does")  # fmt: skip
        if self._solver is None or self._cars != cars:
            hessian = sparse.kron(sparse.identity(cars), sparse.csc_matrix(self.hessian))
            solver = self._osqp.OSQP()
            solver.setup(
                sparse.triu(hessian, format="csc"), q, sparse.identity(q.size, format="csc"),
                lo, hi, eps_abs=TOLERANCE, eps_rel=TOLERANCE, verbose=False,
            )  # fmt: skip
            self._solver, self._cars = solver, cars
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
        return np.clip(result.x, lo, hi).reshape(cars, -1)


class Condensed(NamedTuple):
    """The horizon's QP in the forces u [kN] (cost u' H u / 2 + (L x_0 + M w)' u + const, w the
    road velocities [m/s] of its periods) and its prediction of the states x_0 ... x_H
    (stacked: free x_0 + forced u + by_road w)."""

    hessian: FloatArray
    linear: FloatArray
    road_linear: FloatArray
    free: FloatArray
    forced: FloatArray
    by_road: FloatArray

    def predict(self, state: FloatArray, u: FloatArray, road: FloatArray | None) -> FloatArray:
        """(cars, H + 1, n): the predicted states from the states (cars, n) under the forces u
        [kN] (cars, H) and the road velocities (cars, H) or None (zero)."""
        stacked = state @ self.free.T + u @ self.forced.T
        if road is not None:
            stacked += road @ self.by_road.T
        return stacked.reshape(state.shape[0], -1, state.shape[1])


def _condensed(design, vehicle, dt: float, steps: int) -> Condensed:
    """The quarter car's QP of the horizon: :func:`condense` of the LQR's plant with the
    road velocity under the wheel as the disturbance."""
    road = np.zeros((design.a.shape[0], 1))  # the road velocity enters the car's states only
    road[:4, 0] = linear_state_space(vehicle, 0.0)[1][:, 1]
    return condense(design, road, dt, steps)


def condense(design, road: FloatArray, dt: float, steps: int) -> Condensed:
    """The QP of the horizon (:class:`Condensed`) of an LQR design (its plant x' = A x + B F
    with m damper forces F [N], its cost Q, N, R) with the road velocities w [m/s] entering
    by ``road`` (n, r): the ZOH discretisation of both inputs, the cost summed period by
    period (Q dt, N dt, R dt) and the discrete LQR's cost-to-go at the horizon's end. The
    horizon's forces are stacked period by period, m a period, as are its road velocities."""
    import control

    size, m = design.b.shape
    system = control.c2d(control.ss(design.a, np.hstack([design.b, road]), np.eye(size), 0.0), dt)
    a = np.asarray(system.A)
    b, e = np.asarray(system.B)[:, :m] * 1e3, np.asarray(system.B)[:, m:]  # per kN, per m/s
    q, n, r = design.q * dt, design.n * dt * 1e3, design.r * dt * 1e6
    _, terminal, _ = control.dlqr(a, b, q, r, n)
    # x_k = A^k x_0 + sum_j A^(k-1-j) (B u_j + E w_j) for k = 0 ... steps
    powers = [np.linalg.matrix_power(a, k) for k in range(steps + 1)]
    free = np.vstack(powers)  # (steps + 1) n x n

    def driven(matrix: FloatArray) -> FloatArray:
        width = matrix.shape[1]
        out = np.zeros(((steps + 1) * size, steps * width))
        for k in range(1, steps + 1):
            for j in range(k):
                out[k * size : (k + 1) * size, j * width : (j + 1) * width] = (
                    powers[k - 1 - j] @ matrix
                )
        return out

    forced, by_road = driven(b), driven(e)
    weight = np.kron(np.eye(steps + 1), q)
    weight[-size:, -size:] = terminal
    cross = np.zeros(((steps + 1) * size, steps * m))
    for k in range(steps):
        cross[k * size : (k + 1) * size, k * m : (k + 1) * m] = n
    hessian = 2 * (forced.T @ weight @ forced + forced.T @ cross + cross.T @ forced
                   + np.kron(np.eye(steps), r))  # fmt: skip
    linear = 2 * (forced.T @ weight @ free + cross.T @ free)
    road_linear = 2 * (forced.T @ weight @ by_road + cross.T @ by_road)
    return Condensed(hessian, linear, road_linear, free, forced, by_road)
