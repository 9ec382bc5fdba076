"""Nonlinear model-predictive control of the quarter car on the engine's own model.

Every ``replan`` [s] the controller plans the coil-current commands of the next ``horizon``
[s], one per control period, from the car's present state and the road ahead, and applies
the plan's first ``replan`` seconds. The model it plans on is the environment's: the compiled
period (coil lag, RK4 steps, car and damper) run forward under the commands and its discrete
adjoint for the gradient (:class:`~mr_suspension_env.controllers.commanded.CommandedRide`),
so nothing in it is a second definition of the car. The plan minimises, per car,

    mean(a_w^2) / A^2 + deflection * mean(d^2) / D^2 + tyre_load * mean(dF^2) / T^2

over the horizon's nominal steps: a_w the Wk-weighted body acceleration (the benchmark's
comfort figure), the Wk filter's states carried in from the periods already driven, d the
suspension deflection and dF the dynamic tyre load as a share of the static load; the scales
are A = 1 m/s^2, D = 10 mm and T = 10 % (:data:`SCALES`), so the weights say how much a
deflection of 10 mm costs against a weighted acceleration of 1 m/s^2. L-BFGS-B (scipy) finds
the commands within the coil's range, at most ``iterations`` iterations, warm-started from
the previous plan shifted by ``replan``; each car's problem on its own, so that a car's plan
does not depend on the others of its batch.

What the controller knows comes from its observation:

* the state: deflection, body and wheel velocity and tyre deflection (``observation="kalman"``:
  the Kalman estimate from noisy sensors; ``"full"`` or ``"privileged"``: the true state);
* the coil current: from its own commands through the coil's lag, as the engine has it;
* the road ahead (``preview=True``): the preview sensor's readings, with ``memory`` (the
  default) every reading so far averaged per point of the road (:class:`RoadMemory`: for the
  default sensor five times finer than one look, with a third of its noise), without it the
  present readings alone; interpolated in time by a cubic spline (its derivative the road's
  velocity), held at the last point beyond the sensor's horizon. The wheel's position is the
  road under the wheel now plus the tyre deflection;
* without preview, the road is held at its present height (the best guess of a random road
  whose velocity is white: :func:`road_held`).

Between plans the controller runs open loop on its last plan. It keeps each car's plan, time,
coil current, Wk states and remembered road from period to period: a car's new episode needs
``predict(..., episode_start=...)`` or :meth:`NMPC.reset` (as every stateful controller here).
Dampers without internal states only (the ANFIS and the linear model): a LuGre damper is
refused, since the adjoint does not follow its states. Plan time is counted in
:attr:`NMPC.plan_seconds`. ``horizon`` and ``replan`` run as whole control periods (rounded;
:meth:`NMPC.parameters` gives them as they run).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from mr_suspension_env.controllers.base import Controller, Readings
from mr_suspension_env.controllers.commanded import START_STATE, CommandedRide
from mr_suspension_env.controllers.road_ahead import (
    RoadMemory,
    road_from_readings,
    road_held,
    seconds,
)
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.metrics import filter_transpose, wk_filter

# scipy's optimize and signal are imported where they are used: importing them takes longer
# than the rest of the controllers.

#: The cost's scales: weighted acceleration [m/s^2], deflection [m], dynamic tyre load [share
#: of the static load].
SCALES = (1.0, 0.01, 0.1)
#: The horizon and re-planning interval [s] by ``preview``, tuned on roads 0-7
#: (``experiments/tune_nmpc.py``): with the road ahead a longer look pays; with the road held,
#: a long plan follows a road that is not there (0.4 s without preview: a_w 8 % above 0 A's).
TUNED = {True: {"horizon": 0.4, "replan": 0.1}, False: {"horizon": 0.15, "replan": 0.05}}


def schedule(dt: float, horizon: Any, replan: Any) -> tuple[int, int]:
    """(horizon, replan interval) in whole control periods of ``dt`` [s] (rounded), checked:
    a horizon of at least one period, a replan interval from one period to the horizon."""
    steps = round(seconds("horizon", horizon) / dt)
    every = round(seconds("replan", replan) / dt)
    if steps < 1:
        raise ValueError(f"horizon must be at least one control period ({dt} s); got {horizon}")
    if not 1 <= every <= steps:
        raise ValueError(f"replan must lie between one control period ({dt} s) and the horizon "
                         f"({steps * dt:g} s); got {replan}")  # fmt: skip
    return steps, every


def check_options(iterations: Any, **weights: Any) -> int:
    """The iterations (a whole number >= 1), each weight checked finite and >= 0."""
    if isinstance(iterations, bool) or not (
        isinstance(iterations, int | np.integer) and iterations >= 1
    ):
        raise ValueError(f"iterations must be a whole number >= 1; got {iterations!r}")
    for name, value in weights.items():
        if isinstance(value, bool) or not (
            isinstance(value, int | float | np.integer | np.floating)
            and math.isfinite(value)
            and value >= 0
        ):
            raise ValueError(f"{name} must be a finite weight >= 0; got {value!r}")
    return int(iterations)


class NMPC(Controller):
    """Nonlinear MPC over ``horizon`` [s], re-planned every ``replan`` [s] (see the module
    docstring); left out, they are those tuned on roads 0-7 by ``experiments/tune_nmpc.py``
    with and without preview (:data:`TUNED`), as the other defaults. ``deflection`` and
    ``tyre_load`` weigh the held figures against comfort; ``preview=True`` reads the road
    ahead from the preview sensor (the environment needs ``preview``), False plans with the
    road held at its present height; ``memory`` remembers the readings (:class:`RoadMemory`);
    a horizon beyond the sensor's reach holds the road at its last reading."""

    needs = ("suspension_deflection", "body_velocity", "tyre_deflection", "wheel_velocity")

    def __init__(
        self,
        env: Any,
        horizon: float | None = None,
        replan: float | None = None,
        iterations: int = 10,
        deflection: float = 0.1,
        tyre_load: float = 0.0,
        preview: bool = True,
        memory: bool = True,
    ) -> None:
        super().__init__(env)
        config = self.config
        dt = config.control_period
        for name, value in (("preview", preview), ("memory", memory)):
            if not isinstance(value, bool | np.bool_):
                raise ValueError(f"{name} must be True or False; got {value!r}")
        tuned = TUNED[bool(preview)]
        horizon = tuned["horizon"] if horizon is None else horizon
        replan = tuned["replan"] if replan is None else replan
        self.steps, self.every = schedule(dt, horizon, replan)
        # both in whole control periods, as they run
        self.horizon, self.replan = self.steps * dt, self.every * dt
        self.iterations = check_options(iterations, deflection=deflection, tyre_load=tyre_load)
        self.remember = bool(memory)
        self.memory: RoadMemory | None = None
        self.weights = {"deflection": float(deflection), "tyre_load": float(tyre_load)}
        self.preview = bool(preview)
        if self.preview and config.preview is None:
            raise ValueError(
                "NMPC(preview=True) reads the road-preview sensor: make the environment with "
                "preview=True (or a PreviewSpec), or plan without it: NMPC(env, preview=False)"
            )
        CommandedRide.check(config, "NMPC (it plans on the engine's adjoint)")
        self.ride = CommandedRide(config, parallel=False)
        self.sos = wk_filter(1.0 / self.ride.h)  # the Wk filter at the ride's sample rate
        #: the times [s] from now of the horizon's RK4 stages (steps * substeps, 3)
        self._times = self.ride.stage_times(self.steps)
        self._cars = 0
        #: wall time [s] spent planning so far (the road ahead, the optimisation and the Wk
        #: states' update of every car due a plan), and the number of plans (one a car a plan)
        self.plan_seconds, self.plans = 0.0, 0

    def reset(self) -> None:
        self._cars = 0

    def _restart(self, cars: np.ndarray) -> None:
        if self._cars == len(cars):
            self._fresh(cars)

    def _fresh(self, cars: np.ndarray | slice) -> None:
        """A new episode for ``cars``: at rest, coil off, no plan."""
        self._plan[cars] = self.lo
        self._age[cars] = 0
        self._time[cars] = 0.0
        self._current[cars] = 0.0
        self._wk[:, cars] = 0.0
        if self.memory is not None:
            self.memory.forget(cars)

    def _size(self, cars: int) -> None:
        if self._cars != cars:
            self._cars = cars
            self._plan = np.full((cars, self.steps), float(self.lo))
            self._age = np.zeros(cars, dtype=int)  # periods since the last plan
            self._time = np.zeros(cars)  # [s] since the episode's start
            if self.preview and self.remember:
                self.memory = RoadMemory(self.config.preview, self.config.control_period, cars)
            self._current = np.zeros(cars)  # the coil current [A] at the period's start
            self._wk = np.zeros((len(self.sos), cars, 2))  # the Wk filter's states (scipy's zi)
            self._fresh(slice(None))

    def current(self, x: Readings) -> FloatArray:
        self._size(len(x["body_velocity"]))
        if self.memory is not None:
            self.memory.add(self._time, self._readings(x, slice(None)))
        due = np.flatnonzero(self._age % self.every == 0)
        if due.size:
            began = time.perf_counter()
            self._age[due] = 0
            start, road_z, road_v = self.situation(x, due)
            self._plan[due] = self.plan(start, road_z, road_v, self._wk[:, due], self._plan[due])
            self._advance_wk(due, start, road_z, road_v)
            self.plan_seconds += time.perf_counter() - began
            self.plans += due.size
        command = self._plan[np.arange(self._cars), self._age]
        self._current = self.ride.next_current(command, self._current)
        self._age += 1
        self._time += self.config.control_period
        return command

    # ------------------------------------------------------------------ what the car knows
    def _readings(self, x: Readings, cars: np.ndarray | slice) -> FloatArray:
        """(cars, points): the preview sensor's readings [m] of ``cars`` now."""
        points = self.config.preview.points
        return np.stack([x[f"road_ahead_{j}"][cars] for j in range(points)], axis=1)

    def situation(self, x: Readings, cars: np.ndarray) -> tuple[FloatArray, ...]:
        """The start (cars, 5: :data:`~mr_suspension_env.controllers.commanded.START_STATE`)
        and the road over the horizon (elevation, velocity at the stage times) of ``cars``."""
        self._size(len(x["body_velocity"]))
        if self.memory is not None:
            road_z, road_v = self.memory.road(cars, self._time[cars], self._times)
        elif self.preview:
            spec = self.config.preview
            road_z, road_v = road_from_readings(self._readings(x, cars), spec.times, self._times)
        else:
            road_z, road_v = road_held(len(cars), self._times)
        start = np.empty((len(cars), len(START_STATE)))
        start[:, 2] = road_z[:, 0, 0] + x["tyre_deflection"][cars]  # z_u = z_r + (z_u - z_r)
        start[:, 0] = start[:, 2] + x["suspension_deflection"][cars]
        start[:, 1] = x["body_velocity"][cars]
        start[:, 3] = x["wheel_velocity"][cars]
        start[:, 4] = self._current[cars]
        return start, road_z, road_v

    # ------------------------------------------------------------------ the plan
    def cost(
        self, samples: FloatArray, wk: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Each car's cost (cars,) of ``samples`` (cars, 3, steps) with the Wk filter starting
        from ``wk`` (sections, cars, 2: scipy's ``zi``), its derivative with respect to each
        sample, and the weighted accelerations."""
        from scipy import signal

        a_scale, d_scale, t_scale = SCALES
        count = samples.shape[2]
        weighted, _ = signal.sosfilt(self.sos, samples[:, 0], axis=-1, zi=wk)
        load = samples[:, 2] / self.ride.static_load - 1.0
        w_d = self.weights["deflection"] / d_scale**2
        w_t = self.weights["tyre_load"] / t_scale**2
        comfort = np.mean(weighted**2, axis=1) / a_scale**2
        value = comfort + w_d * np.mean(samples[:, 1] ** 2, axis=1) + w_t * np.mean(load**2, axis=1)
        d_samples = np.empty(samples.shape)
        back = filter_transpose(self.sos, weighted)
        d_samples[:, 0] = 2.0 * back / (count * a_scale**2)
        d_samples[:, 1] = 2.0 * w_d * samples[:, 1] / count
        d_samples[:, 2] = 2.0 * w_t * load / (count * self.ride.static_load)
        return value, d_samples, weighted

    def plan(
        self,
        start: FloatArray,
        road_z: FloatArray,
        road_v: FloatArray,
        wk: FloatArray,
        guess: FloatArray,
    ) -> FloatArray:
        """The planned commands [A] (cars, H) from ``start`` on the road over the horizon, the
        Wk filter's states ``wk`` and the previous plan ``guess`` (cars, H), shifted here by
        the replan interval. Each car's problem is optimised on its own, so that a car's plan
        does not depend on the others of its batch (the seeds of a run, the cars due a plan
        together)."""
        from scipy import optimize

        shifted = np.concatenate(
            [guess[:, self.every :], np.repeat(guess[:, -1:], self.every, axis=1)], axis=1
        )
        planned = np.empty(shifted.shape)
        for k in range(start.shape[0]):
            car = slice(k, k + 1)

            def fun(commands: FloatArray, car=car) -> tuple[float, FloatArray]:
                samples, jac = self.ride.run(commands[None], start[car], road_z[car], road_v[car])
                value, d_samples, _ = self.cost(samples, wk[:, car])
                return float(value[0]), self.ride.gradient(jac, d_samples)[0]

            result = optimize.minimize(
                fun,
                np.clip(shifted[k], self.lo, self.hi),
                jac=True,
                method="L-BFGS-B",
                bounds=optimize.Bounds(self.lo, self.hi),
                options={"maxiter": self.iterations},
            )
            planned[k] = np.clip(result.x, self.lo, self.hi)
        return planned

    def _advance_wk(self, cars: np.ndarray, start, road_z, road_v) -> None:
        """The Wk filter's states after the periods the new plan will drive before the next
        one, from the accelerations the model predicts for them."""
        from scipy import signal

        driven = self.every * self.ride.substeps
        samples, _ = self.ride.run(
            self._plan[cars, : self.every], start, road_z[:, :driven], road_v[:, :driven]
        )
        _, self._wk[:, cars] = signal.sosfilt(
            self.sos, samples[:, 0], axis=-1, zi=self._wk[:, cars]
        )

    def plan_time_per_period(self) -> float:
        """Mean wall time [s] of planning per car and control period so far."""
        periods = self.plans * self.every
        return self.plan_seconds / periods if periods else math.nan

    def parameters(self) -> dict[str, Any]:
        return {"horizon": self.horizon, "replan": self.replan, "iterations": self.iterations,
                **self.weights, "preview": self.preview, "memory": self.remember}  # fmt: skip
