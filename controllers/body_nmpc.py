"""Nonlinear model-predictive control of the half and full car: every damper planned together
on the engine's own model, as :class:`~mr_suspension_env.controllers.nmpc.NMPC` plans the
quarter car's.

Every ``replan`` [s] the controller plans the coil-current commands of every damper over the
next ``horizon`` [s], one per control period, from the car's present state and each wheel's
road over the horizon, and applies the plan's first ``replan`` seconds. The model is the
environment's body period run forward under the commands, with its discrete adjoint for the
gradient (:class:`~mr_suspension_env.controllers.body_commanded.BodyCommandedRide`). The plan
minimises, per car,

    mean(a_w^2 + (0.40 a_w,pitch)^2 + (0.63 a_w,roll)^2) / A^2
        + deflection * mean_c mean(d_c^2) / D^2 + tyre_load * mean_c mean(dF_c^2) / T^2

over the horizon's nominal steps: a_w the seat's Wk-weighted vertical acceleration and the
We-weighted pitch and roll accelerations with ISO 2631-1's seat factors (the square of the
vibration total value, the body cars' reward terms), the filters' states carried in from the
periods already driven, d_c and dF_c each corner's deflection and dynamic tyre load; the scales
are the quarter car's NMPC's (:data:`~mr_suspension_env.controllers.nmpc.SCALES`). L-BFGS-B
(scipy), at most ``iterations`` iterations, warm-started from the previous plan shifted; each
car's problem on its own.

What the controller knows comes from its observation ("kalman-body": the whole body's Kalman
estimate; "privileged": the true state): each corner's deflection, tyre deflection and wheel
velocity, the body's rates, and each coil's current. The body's heave, pitch (and roll) are
the least-squares fit of the corners' heights over their roads, and each wheel's road now is
where that puts it (the full car's four corners over-determine the body's three coordinates:
the misfit is the road's warp, taken into the roads). The road over the horizon, by
``preview``:

* ``True``: the look-ahead sensor's readings of every wheel (the environment needs
  ``preview``), remembered and averaged as the quarter car's NMPC does
  (:class:`~mr_suspension_env.controllers.road_ahead.RoadMemory`, with ``memory``);
* ``"wheelbase"``: no look-ahead sensor; the rear wheels' road is the front wheels' a wheelbase
  earlier as their estimate tells it (:class:`~mr_suspension_env.controllers.wheelbase.
  WheelbaseRoad`), held still where it is not yet known and under the front wheels;
* ``False``: held still under every wheel.

Dampers without internal states only. Per-car state between calls (plan, filter states,
road memory): a new episode needs ``predict(..., episode_start=...)`` or :meth:`reset`.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from mr_suspension_env.controllers.base import episode_starts
from mr_suspension_env.controllers.body_commanded import BodyCommandedRide
from mr_suspension_env.controllers.body_mpc import check_preview, wheel_acceleration_columns
from mr_suspension_env.controllers.corners import _actions, _batch, body_config
from mr_suspension_env.controllers.nmpc import SCALES, TUNED, check_options, schedule
from mr_suspension_env.controllers.road_ahead import RoadMemory, road_from_readings
from mr_suspension_env.controllers.wheelbase import WheelbaseRoad
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.body_adjoint import DEFLECTION, PITCH, ROLL, SEAT, TYRE
from mr_suspension_env.envs.body_spec import observation_names
from mr_suspension_env.metrics import SEAT_ROTATION_FACTORS, filter_transpose, we_filter, wk_filter
from mr_suspension_env.vehicle import body

__all__ = ["BodyNMPC"]

#: The observation modes that hold the state the plan starts from.
MODES = ("kalman-body", "privileged")
#: The horizon and re-planning interval [s] by preview: tuned on the full car with the look-
#: ahead sensor and with the wheelbase preview (``experiments/tune_body_nmpc.py``, seeds 0-7:
#: a horizon past the 140 ms the wheelbase knows plans on a road held still); without
#: preview, the quarter car's NMPC's (:data:`~mr_suspension_env.controllers.nmpc.TUNED`).
BODY_TUNED = {True: {"horizon": 0.4, "replan": 0.1},
              "wheelbase": {"horizon": 0.15, "replan": 0.05}, False: TUNED[False]}  # fmt: skip


class BodyNMPC:
    """Nonlinear MPC of every damper of a half or full car over ``horizon`` [s], re-planned
    every ``replan`` [s] (the module docstring); left out, they are :data:`BODY_TUNED`'s for
    the preview."""

    def __init__(self, env: Any, horizon: float | None = None, replan: float | None = None,
                 iterations: int = 10, deflection: float = 0.1, tyre_load: float = 0.0,
                 preview: bool | str = True, memory: bool = True) -> None:  # fmt: skip
        self.config = config = body_config(env)
        if config.observation not in MODES:
            raise ValueError(f"BodyNMPC starts its plans from the body's state: observation one "
                             f"of {list(MODES)}; got {config.observation!r}")  # fmt: skip
        self.preview = check_preview("BodyNMPC", preview, config)
        if not isinstance(memory, bool | np.bool_):
            raise ValueError(f"memory must be True or False; got {memory!r}")
        dt = config.control_period
        tuned = BODY_TUNED[self.preview]
        horizon = tuned["horizon"] if horizon is None else horizon
        replan = tuned["replan"] if replan is None else replan
        self.steps, self.every = schedule(dt, horizon, replan)
        self.horizon, self.replan = self.steps * dt, self.every * dt
        self.iterations = check_options(iterations, deflection=deflection, tyre_load=tyre_load)
        self.weights = {"deflection": float(deflection), "tyre_load": float(tyre_load)}
        self.remember = bool(memory)
        self.ride = BodyCommandedRide(config, parallel=False)
        self.lo, self.hi = config.damper.current_range
        self.corners = n = config.corners
        rate = 1.0 / self.ride.h
        #: the filters of the cost's comfort terms: the seat's Wk, pitch's (and roll's) We,
        #: each with its sample row and its factor
        self._filters = [(wk_filter(rate), SEAT, 1.0),
                         (we_filter(rate), PITCH, SEAT_ROTATION_FACTORS["pitch"])]  # fmt: skip
        if n == 4:
            self._filters.append((we_filter(rate), ROLL, SEAT_ROTATION_FACTORS["roll"]))
        self._times = self.ride.stage_times(self.steps)
        entries = observation_names(config)
        names = [name for name, _, _ in entries]
        self.size = len(names)
        self.scales = np.array([scale for _, _, scale in entries])

        def cols(entry: str) -> list[int]:
            return [names.index(f"{c}_{entry}") for c in config.corner_names]

        self._columns = {key: cols(key) for key in ("suspension_deflection", "tyre_deflection",
                                                    "wheel_velocity", "current")}  # fmt: skip
        rates = ("heave_velocity", "pitch_rate", "roll_rate")[: config.coordinates]
        self._columns["rates"] = [names.index(r) for r in rates]
        if self.preview is True:
            spec = config.preview
            ahead = [f"{c}_road_ahead_{j}" for c in config.corner_names for j in range(spec.points)]
            self._columns["ahead"] = [names.index(name) for name in ahead]
        self._wheel_acceleration = wheel_acceleration_columns(config)
        self._fit = np.linalg.pinv(config.levers)  # the body's coordinates from corner heights
        self._cars = 0
        #: wall time [s] spent planning and the number of plans (one a car a plan)
        self.plan_seconds, self.plans = 0.0, 0

    # ------------------------------------------------------------------ per-car state
    def reset(self) -> None:
        self._cars = 0

    def _size(self, cars: int) -> None:
        if self._cars == cars:
            return
        self._cars = cars
        self._plan = np.full((cars, self.steps, self.corners), float(self.lo))
        self._age = np.zeros(cars, dtype=int)
        self._time = np.zeros(cars)
        self._zi = [np.zeros((len(sos), cars, 2)) for sos, _, _ in self._filters]
        self.memory = None
        if self.preview is True and self.remember:
            period = self.config.control_period
            self.memory = RoadMemory(self.config.preview, period, cars * self.corners)
        self.wheelbase = WheelbaseRoad(self.config, cars) if self.preview == "wheelbase" else None

    def _fresh(self, cars: np.ndarray) -> None:
        self._plan[cars] = self.lo
        self._age[cars], self._time[cars] = 0, 0.0
        for zi in self._zi:
            zi[:, cars] = 0.0
        if self.memory is not None:
            rows = (cars[:, None] * self.corners + np.arange(self.corners)).ravel()
            self.memory.forget(rows)
        if self.wheelbase is not None:
            self.wheelbase.reset(cars)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        """Actions (n, corners) for observations (n, k) (or one), in the environment's action
        mode; ``episode_start`` (n,) starts the cars' episodes anew."""
        obs, single = _batch(observation, self.size, "BodyNMPC")
        values = obs * self.scales
        cars = values.shape[0]
        self._size(cars)
        if episode_start is not None:
            self._fresh(np.flatnonzero(episode_starts(episode_start, cars)))
        self._learn(values)
        due = np.flatnonzero(self._age % self.every == 0)
        if due.size:
            began = time.perf_counter()
            self._age[due] = 0
            start, road_z, road_v = self.situation(values, due)
            self._plan[due] = self.plan(start, road_z, road_v, due)
            self._advance_filters(due, start, road_z, road_v)
            self.plan_seconds += time.perf_counter() - began
            self.plans += due.size
        command = self._plan[np.arange(cars), self._age]
        self._age += 1
        self._time += self.config.control_period
        action = _actions(self.config, command)
        return (action[0] if single else action), state

    # ------------------------------------------------------------------ what the car knows
    def _learn(self, values: FloatArray) -> None:
        """This period's readings into the road's memory or the wheelbase estimate."""
        if self.memory is not None:
            readings = values[:, self._columns["ahead"]].reshape(-1, self.config.preview.points)
            self.memory.add(np.repeat(self._time, self.corners), readings)
        if self.wheelbase is not None:
            c, at = self._columns, self._wheel_acceleration
            self.wheelbase.add(values[:, c["wheel_velocity"]], values[:, c["tyre_deflection"]],
                               None if at is None else values[:, at])  # fmt: skip

    def roads(self, values: FloatArray, cars: np.ndarray) -> tuple[FloatArray, FloatArray]:
        """Each wheel's road (elevation [m], velocity [m/s]) over the horizon's stage times
        (len(cars), steps, 3, corners), the elevation on a datum of its own per wheel."""
        n, shape = self.corners, (len(cars), *self._times.shape, self.corners)
        if self.preview == "wheelbase":
            return self.wheelbase.stage_road(cars, self._times)
        if self.preview is False:
            return np.zeros(shape), np.zeros(shape)
        rows = (cars[:, None] * n + np.arange(n)).ravel()
        if self.memory is not None:
            z, v = self.memory.road(rows, np.repeat(self._time[cars], n), self._times)
        else:
            readings = values[cars][:, self._columns["ahead"]].reshape(len(rows), -1)
            z, v = road_from_readings(readings, self.config.preview.times, self._times)
        order = (0, 2, 3, 1)  # (cars, corners, steps, 3) -> (cars, steps, 3, corners)
        return (z.reshape(len(cars), n, *self._times.shape).transpose(order),
                v.reshape(len(cars), n, *self._times.shape).transpose(order))  # fmt: skip

    def situation(self, values: FloatArray, cars: np.ndarray) -> tuple[FloatArray, ...]:
        """The start (len(cars), 14 + corners: the ride's state and currents) and each wheel's
        road over the horizon (:meth:`roads`, moved to the heights the start puts them at)."""
        c = self._columns
        x = values[cars]
        road_z, road_v = self.roads(values, cars)
        d, tyre = x[:, c["suspension_deflection"]], x[:, c["tyre_deflection"]]
        # the body's coordinates from the corners' heights over their roads, least squares
        q = (d + tyre + road_z[:, 0, 0]) @ self._fit.T
        wheel = q @ self.config.levers.T - d  # z_u, exactly the deflections observed
        road_z = road_z + (wheel - tyre - road_z[:, 0, 0])[:, None, None, :]
        start = np.zeros((len(cars), self.ride.start_size))
        k, n = self.config.coordinates, self.corners
        start[:, :k] = q
        start[:, body.Q.wheel : body.Q.wheel + n] = wheel
        dq = body.X.dq
        start[:, dq : dq + k] = x[:, c["rates"]]
        start[:, dq + body.Q.wheel : dq + body.Q.wheel + n] = x[:, c["wheel_velocity"]]
        start[:, body.X_SIZE :] = x[:, c["current"]]
        return start, road_z, road_v

    # ------------------------------------------------------------------ the plan
    def cost(self, samples: FloatArray, zi: list[FloatArray]) -> tuple[FloatArray, FloatArray]:
        """Each car's cost (cars,) of ``samples`` (cars, 11, steps) with the comfort filters
        starting from ``zi`` (scipy's, one per filter), and its derivative per sample."""
        from scipy import signal

        a_scale, d_scale, t_scale = SCALES
        count, n = samples.shape[2], self.corners
        value = np.zeros(samples.shape[0])
        grad = np.zeros(samples.shape)
        for (sos, row, factor), start in zip(self._filters, zi, strict=True):
            weighted, _ = signal.sosfilt(sos, samples[:, row], axis=-1, zi=start)
            weight = (factor / a_scale) ** 2
            value += weight * np.mean(weighted**2, axis=1)
            back = filter_transpose(sos, weighted)
            grad[:, row] = 2.0 * weight * back / count
        static = self.ride.static_load[None, :, None]
        deflection = samples[:, DEFLECTION : DEFLECTION + n]
        load = samples[:, TYRE : TYRE + n] / static - 1.0
        w_d = self.weights["deflection"] / (n * d_scale**2)
        w_t = self.weights["tyre_load"] / (n * t_scale**2)
        value += w_d * np.mean(deflection**2, axis=2).sum(1) + w_t * np.mean(load**2, axis=2).sum(1)
        grad[:, DEFLECTION : DEFLECTION + n] = 2.0 * w_d * deflection / count
        grad[:, TYRE : TYRE + n] = 2.0 * w_t * load / (count * static)
        return value, grad

    def plan(self, start: FloatArray, road_z: FloatArray, road_v: FloatArray,
             cars: np.ndarray) -> FloatArray:  # fmt: skip
        """The planned commands [A] (len(cars), H, corners) of ``cars`` from ``start`` on the
        roads, warm-started from their previous plans shifted by the replan interval."""
        from scipy import optimize

        guess = self._plan[cars]
        held = np.repeat(guess[:, -1:], self.every, axis=1)  # the last command, held
        shifted = np.concatenate([guess[:, self.every :], held], axis=1)
        planned = np.empty(shifted.shape)
        shape = (1, self.steps, self.corners)
        for k, car in enumerate(cars):
            one = slice(k, k + 1)
            zi = [states[:, car : car + 1] for states in self._zi]

            def fun(flat: FloatArray, one=one, zi=zi) -> tuple[float, FloatArray]:
                samples, jac = self.ride.run(flat.reshape(shape), start[one], road_z[one],
                                             road_v[one])  # fmt: skip
                value, d_samples = self.cost(samples, zi)
                return float(value[0]), self.ride.gradient(jac, d_samples).ravel()

            result = optimize.minimize(fun, np.clip(shifted[k], self.lo, self.hi).ravel(),
                                       jac=True, method="L-BFGS-B",
                                       bounds=optimize.Bounds(self.lo, self.hi),
                                       options={"maxiter": self.iterations})  # fmt: skip
            planned[k] = np.clip(result.x, self.lo, self.hi).reshape(shape[1:])
        return planned

    def _advance_filters(self, cars: np.ndarray, start, road_z, road_v) -> None:
        """The comfort filters' states after the periods the new plan drives before the next
        one, from the accelerations the model predicts for them."""
        from scipy import signal

        driven = self.every * self.ride.substeps
        samples, _ = self.ride.run(self._plan[cars, : self.every], start,
                                   road_z[:, :driven], road_v[:, :driven])  # fmt: skip
        for (sos, row, _), zi in zip(self._filters, self._zi, strict=True):
            _, zi[:, cars] = signal.sosfilt(sos, samples[:, row], axis=-1, zi=zi[:, cars])

    def plan_time_per_period(self) -> float:
        """Mean wall time [s] of planning per car and control period so far."""
        periods = self.plans * self.every
        return self.plan_seconds / periods if periods else math.nan

    def parameters(self) -> dict[str, Any]:
        return {"horizon": self.horizon, "replan": self.replan, "iterations": self.iterations,
                **self.weights, "preview": self.preview, "memory": self.remember}  # fmt: skip
