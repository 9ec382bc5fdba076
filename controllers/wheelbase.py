"""Wheelbase preview: the road the rear wheels will meet is the road the front wheels met a
wheelbase earlier (``wheelbase / speed`` later: 140 ms at 20 m/s on the default car), so a
car with a front axle previews its rear wheels' road without a look-ahead sensor.

:class:`WheelbaseRoad` estimates each front wheel's road from that corner's own state
estimate, every control period: the road's mean velocity over the period is the wheel's mean
velocity less the rate of its tyre deflection (z_r = z_u - (z_u - z_r)),

    u_k = (v_u(t_k) + v_u(t_k+1)) / 2 + dt (a_u(t_k) - a_u(t_k+1)) / 12
          - ((z_u - z_r)(t_k+1) - (z_u - z_r)(t_k)) / dt,

the wheel's mean velocity by the trapezoid rule with its end correction from the wheel's
acceleration (Euler-Maclaurin), from the estimated wheel velocity and tyre deflection and the
measured wheel acceleration (the "kalman-body" observation's ``*_wheel_velocity``,
``*_tyre_deflection`` and ``*_measured_wheel_acceleration``: the filter's error is the
estimate's). Without the acceleration, the trapezoid alone: on class C at 20 m/s its error is
about 5 % of the road velocity's RMS, against 1.4 % with the correction (the true state). A
rear corner's road over a future period is its front corner's (same track) over the period
a wheelbase earlier, where that lies in the past; the rest of the horizon, and the front
corners' road, is held still (velocity 0), as without preview. Before the episode's start
the road is level (the tracks start level: :func:`~mr_suspension_env.roads.tracks.track_at`).

The estimate is per car and per episode: :meth:`WheelbaseRoad.reset` for a car's new
episode, :meth:`WheelbaseRoad.add` once every control period with that period's
observation (the first one, at the reset, starts the history).
"""

from __future__ import annotations

import math

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs.body_spec import BodyCarConfig

__all__ = ["WheelbaseRoad"]


class WheelbaseRoad:
    """The road of every wheel of ``cars`` half or full cars of ``config`` over the coming
    periods, as the front wheels' estimated road tells it (see the module docstring)."""

    def __init__(self, config: BodyCarConfig, cars: int) -> None:
        self.config, self.cars = config, int(cars)
        self.dt = config.control_period
        track, behind = config.wheel_tracks
        corners = range(config.corners)
        fronts = {track[c]: c for c in corners if behind[c] == 0.0}
        #: each corner's front corner (itself for a front corner) and its delay in periods
        self.source = np.array([fronts[track[c]] for c in corners])
        self.delay = behind / config.road.speed / self.dt
        #: u[car, j, corner]: the estimated mean road velocity [m/s] of period j (front
        #: corners' columns), periods 0 .. k - 1 of the car's episode so far
        self._u = np.zeros((self.cars, config.max_steps + 2, config.corners))
        self._k = np.zeros(self.cars, dtype=int)  # the periods recorded
        self._last = np.zeros((self.cars, 3, config.corners))  # v_u, z_u - z_r, a_u at t_k
        self._started = np.zeros(self.cars, dtype=bool)

    def reset(self, cars: np.ndarray | slice = slice(None)) -> None:
        """A new episode for ``cars``: no history."""
        self._u[cars], self._k[cars], self._started[cars] = 0.0, 0, False

    def add(self, wheel_velocity: FloatArray, tyre_deflection: FloatArray,
            wheel_acceleration: FloatArray | None = None) -> None:  # fmt: skip
        """The estimates (cars, corners) [m/s, m] of this period's observation, and the wheels'
        accelerations [m/s^2] if the observation has them (the trapezoid's end correction)."""
        if wheel_acceleration is None:
            wheel_acceleration = np.zeros_like(wheel_velocity)
        now = np.stack([wheel_velocity, tyre_deflection, wheel_acceleration], axis=1)
        going = np.flatnonzero(self._started)
        if going.size:
            k = self._k[going]
            if np.any(k >= self._u.shape[1]):
                raise ValueError("WheelbaseRoad ran past the episode's length: reset a car's "
                                 "estimate at its new episode")  # fmt: skip
            last = self._last[going]
            wheel = (last[:, 0] + now[going, 0]) / 2 + self.dt * (last[:, 2] - now[going, 2]) / 12
            u = wheel - (now[going, 1] - last[:, 1]) / self.dt
            self._u[going, k] = u
            self._k[going] = k + 1
        self._last[:] = now
        self._started[:] = True

    def velocities(self, cars: np.ndarray, periods: int) -> FloatArray:
        """(len(cars), periods, corners): each wheel's mean road velocity [m/s] over each of
        the next ``periods`` control periods: a rear wheel's its front wheel's a wheelbase
        earlier where that is past, else 0."""
        out = np.zeros((len(cars), periods, self.config.corners))
        for c, (source, delay) in enumerate(zip(self.source, self.delay, strict=True)):
            if delay == 0.0:
                continue  # a front wheel: held still
            for row, car in enumerate(cars):
                k = self._k[car]
                for h in range(periods):
                    out[row, h, c] = self._mean(car, source, k + h - delay, k)
        return out

    def _mean(self, car: int, corner: int, start: float, known: int) -> float:
        """The mean of the piecewise-constant history over [start, start + 1] (in periods),
        0 outside the periods known (before the episode, or not yet driven)."""
        first = math.floor(start)
        share = start - first
        total = 0.0
        for j, weight in ((first, 1.0 - share), (first + 1, share)):
            if 0 <= j < known and weight > 0.0:
                total += weight * self._u[car, j, corner]
        return total

    def stage_road(self, cars: np.ndarray, times: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Each wheel's road at ``times`` [s] from now (steps, 3), relative to its present
        height: elevation [m] and velocity [m/s] (len(cars), steps, 3, corners), the
        elevation the integral of :meth:`velocities` (piecewise linear), the velocity its
        period's mean."""
        periods = math.ceil(times.max() / self.dt - 1e-9)
        v = self.velocities(cars, max(periods, 1))
        z_at = np.concatenate([np.zeros((len(cars), 1, v.shape[2])),
                               np.cumsum(v, axis=1) * self.dt], axis=1)  # fmt: skip
        period = np.clip(np.floor(times / self.dt - 1e-9), 0, v.shape[1] - 1).astype(int)
        into = times - period * self.dt
        velocity = v[:, period]  # (cars, steps, 3, corners)
        elevation = z_at[:, period] + velocity * into[None, :, :, None]
        return elevation, velocity
