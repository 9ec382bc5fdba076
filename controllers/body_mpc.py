"""Model-predictive control of the half and full car's dampers, on the body LQR's model and
cost (:class:`~mr_suspension_env.controllers.corners.BodyLQR`, Wk/We-shaped by default).

The quarter car's MPC (:mod:`mr_suspension_env.controllers.mpc`) on the whole body: at every
period the controller plans every damper's force over a horizon of H periods, minimising the
LQR's cost summed over the horizon plus the discrete LQR's cost-to-go at its end (so that
without constraints and without road input the first planned forces are the discrete LQR's),
each force within the band its damper can give at the present damper motion (the semi-active
constraint: ``band="present"`` of the quarter car's MPC). All cars' problems are one OSQP
call (:class:`~mr_suspension_env.controllers.mpc.BoxQP`).

The road over the horizon: without preview, held still under every wheel; with the
road-preview sensor (``preview=True``; the environment's ``preview``, which reads the road
ahead of every wheel: the rear wheels' the road their front wheels have met), the mean road
velocity of each period under each wheel from that wheel's readings; with
``preview="wheelbase"`` (no look-ahead sensor), the rear wheels' road over the part of the
horizon their front wheels have already driven, estimated from the front corners' state
estimate (:class:`~mr_suspension_env.controllers.wheelbase.WheelbaseRoad`), the rest held
still. The first planned forces reach the dampers through the inverse damper model, as the
continuous body LQR's do.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mr_suspension_env.controllers.base import episode_starts
from mr_suspension_env.controllers.corners import DISCOUNT, BodyLQR
from mr_suspension_env.controllers.mpc import BoxQP, condense, force_bands, period_velocities
from mr_suspension_env.controllers.wheelbase import WheelbaseRoad
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs.body_spec import observation_names

#: The previews a body-car plan takes: none, the look-ahead sensor's, the front wheels' road.
PREVIEWS = (False, True, "wheelbase")


def check_preview(who: str, preview: bool | str, config) -> bool | str:
    """``preview`` checked (:data:`PREVIEWS`); the look-ahead sensor's needs the
    environment's."""
    if isinstance(preview, bool | np.bool_):
        preview = bool(preview)
    elif not (isinstance(preview, str) and preview == "wheelbase"):
        raise ValueError(f"{who} preview must be False, True (the look-ahead sensor) or "
                         f"'wheelbase' (the front wheels' road); got {preview!r}")  # fmt: skip
    if preview is True and config.preview is None:
        raise ValueError(f"{who}(preview=True) reads the road-preview sensor: make the "
                         "environment with preview=True (or a PreviewSpec), or take the front "
                         "wheels' road: preview='wheelbase'")  # fmt: skip
    return preview


def wheel_acceleration_columns(config) -> list[int] | None:
    """The observation's columns of each wheel's acceleration, measured if it has those, else
    true ("privileged"), or None (the wheelbase estimate's trapezoid then goes uncorrected)."""
    names = [name for name, _, _ in observation_names(config)]
    for entry in ("measured_wheel_acceleration", "wheel_acceleration"):
        wanted = [f"{c}_{entry}" for c in config.corner_names]
        if all(name in names for name in wanted):
            return [names.index(name) for name in wanted]
    return None


class BodyMPC(BodyLQR):
    """Model-predictive control of a half or full car over ``horizon`` [s] (see the module
    docstring); the weights are the body LQR's (left out: its tuned ones). ``preview=True``
    reads the road ahead of every wheel from the preview sensor's entries of the observation
    (the environment needs ``preview``); ``"wheelbase"`` gives the rear wheels their front
    wheels' road, estimated; False plans with the road held still."""

    def __init__(self, env: Any, horizon: float = 0.1, deflection: float | None = None,
                 tyre_load: float | None = None, force: float | None = None,
                 shaped: bool = True, preview: bool | str = False) -> None:  # fmt: skip
        super().__init__(env, deflection, tyre_load, force, mapping="continuous", shaped=shaped)
        config, n = self.config, self.config.corners
        dt = config.control_period
        self.horizon = float(horizon)
        self.preview = check_preview("BodyMPC", preview, config)
        self.steps = round(horizon / dt) if math.isfinite(horizon) else 0
        if self.steps < 1:
            raise ValueError(f"horizon must be at least one control period ({dt} s); got {horizon}")
        self._wheelbase: WheelbaseRoad | None = None
        self._wheel_acceleration = wheel_acceleration_columns(config)
        road = np.zeros((self.design.a.shape[0], n))  # the road velocities move the car only
        linear = config.linear_state_space()[1]
        road[: linear.shape[0]] = linear[:, n:]
        # the plant as the LQR designs on it, discounted (corners.DISCOUNT: the full car's road
        # warp is a mode at 0 that no damper moves, whose cost-to-go is otherwise ill-posed)
        plant = self.design._replace(a=self.design.a - DISCOUNT * np.eye(len(self.design.a)))
        self.qp = condense(plant, road, dt, self.steps)
        self.solver = BoxQP(self.qp.hessian)
        if self.preview is True:
            spec = config.preview
            self._road_weights = period_velocities(spec, dt, self.steps)
            names = [name for name, _, _ in self._entries]
            self._ahead = np.array([[names.index(f"{corner}_road_ahead_{j}")
                                     for j in range(spec.points)]
                                    for corner in config.corner_names])  # fmt: skip

    def reset(self) -> None:
        super().reset()
        self.solver.reset()
        self._wheelbase = None

    def plan(self, state: FloatArray, lower: FloatArray, upper: FloatArray,
             road: FloatArray | None = None) -> FloatArray:  # fmt: skip
        """The planned forces [N] (cars, H, corners) from the design's states (cars, n) within
        the bands [lower, upper] [N] (cars, H, corners) of the horizon's periods, with the road
        velocities [m/s] under the wheels (cars, H, corners) of those periods (None: zero)."""
        cars, shape = state.shape[0], (state.shape[0], self.steps, self.config.corners)
        for name, value in (("lower", lower), ("upper", upper), ("road", road)):
            if value is not None and np.shape(value) != shape:
                raise ValueError(f"{name} must have shape (cars, horizon periods, corners) = "
                                 f"{shape}; got {np.shape(value)}")  # fmt: skip
        q = state @ self.qp.linear.T  # kN-scaled, per car
        if road is not None:
            q += road.reshape(cars, -1) @ self.qp.road_linear.T
        flat = self.solver.solve(q, lower.reshape(cars, -1) / 1e3, upper.reshape(cars, -1) / 1e3)
        return 1e3 * flat.reshape(shape)

    def desired_force(self, values: FloatArray, episode_start: Any = None) -> FloatArray:
        """The first planned forces [N, damper axis] (cars, corners)."""
        state = self.state(values, episode_start)
        d, v = self.damper_motion(values)  # the bands at the present motion, held
        lower, upper = (np.repeat(end[:, None], self.steps, axis=1)
                        for end in force_bands(self.config.damper, d, v))  # fmt: skip
        road = None
        if self.preview == "wheelbase":
            road = self.wheelbase_road(values, episode_start)
        elif self.preview:
            road = self.road_ahead(values)
        return self.plan(state, lower, upper, road)[:, 0]

    def wheelbase_road(self, values: FloatArray, episode_start: Any = None) -> FloatArray:
        """(cars, H, corners): the mean road velocity [m/s] of each period of the horizon
        under each wheel from the front wheels' estimated road (advances the estimate by this
        period's observation)."""
        cars, n = values.shape[0], self.config.corners
        if self._wheelbase is None or self._wheelbase.cars != cars:
            self._wheelbase = WheelbaseRoad(self.config, cars)
        elif episode_start is not None:
            self._wheelbase.reset(episode_starts(episode_start, cars))
        x = values[:, self.state_columns]  # deflections, body rates, tyre deflections, wheels
        rates = self.config.coordinates
        accelerations = None if self._wheel_acceleration is None else (
            values[:, self._wheel_acceleration])  # fmt: skip
        self._wheelbase.add(x[:, n + rates + n :], x[:, n + rates : n + rates + n], accelerations)
        return self._wheelbase.velocities(np.arange(cars), self.steps)

    def road_ahead(self, values: FloatArray) -> FloatArray:
        """(cars, H, corners): the mean road velocity [m/s] of each period of the horizon under
        each wheel, from its preview readings (observations in physical units)."""
        readings = values[:, self._ahead]  # (cars, corners, points)
        return np.einsum("ncp,hp->nhc", readings, self._road_weights)

    def parameters(self) -> dict[str, Any]:
        return {"horizon": self.horizon, **self.weights, "shaped": self.shaped,
                "preview": self.preview}  # fmt: skip
