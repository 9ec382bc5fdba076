"""The Kalman filter of a half or full car's whole linear body (the "kalman-body" mode).

The quarter car's filter (:mod:`mr_suspension_env.estimation`) on the body's linear model
(:func:`mr_suspension_env.vehicle.half_car.linear_state_space`,
:func:`~mr_suspension_env.vehicle.full_car.linear_state_space`) with the reference damper of
:func:`~mr_suspension_env.estimation.reference_damping` on every corner. Its state, for n
corners and k body coordinates (heave, pitch and, on the full car, roll):

    x = (d_1..d_n, the body's k rates, z_u - z_r of each corner, v_u of each corner,
         an offset a reading: each corner's three (body, wheel, height), the gyro's k - 1;
         each corner's force error)

and its readings every control period: each corner's body and wheel accelerometer and height
sensor, then the gyro's pitch rate (and roll rate). Where the quarter car's filter on each
corner (the "kalman" mode) sees one corner and treats the rest of the body as a fixed share
of its mass, this one couples the corners through the rigid body and reads the gyro.

Choices, as the quarter car's filter makes them:

* process noise: each wheel's road velocity white with the quarter car's intensity for the
  road's ISO 8608 class and speed (class C for other roads), the wheels' inputs independent.
  The rear wheels ride on the front's road a wheelbase later and the two tracks are
  correlated (:mod:`mr_suspension_env.roads.tracks`); a white-noise model cannot hold a
  delay or a coherence that depends on frequency, so the filter leaves both out;
* each damper's force enters as a known input (its model at the estimated motion and the
  measured current, less the reference damping), with a first-order Markov error state per
  corner (:data:`~mr_suspension_env.estimation.FORCE_NOISE`,
  :data:`~mr_suspension_env.estimation.FORCE_TIME`);
* offsets as slow random walks (:data:`~mr_suspension_env.estimation.OFFSET_TIME`);
  the gyro's as the sensors' are, with its own offset's size.

The full car's eight corner positions hold seven degrees of freedom; their redundant
combination is the road's warp, which the filter integrates from the road velocities (it is
observable through the deflections, as each corner's tyre deflection is through its wheel).
"""

from __future__ import annotations

import math

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.inverse import CompiledForce
from mr_suspension_env.estimation import (
    FORCE_NOISE,
    FORCE_TIME,
    OFFSET_TIME,
    BatchEstimator,
    KalmanModel,
    kalman_observation,
    readings,
    reference_damping,
    road_velocity_intensity,
)

#: A corner's readings, in order (the quarter car's :data:`~mr_suspension_env.estimation.READINGS`).
CORNER_READINGS = 3


class Layout:
    """Where each part of the body filter's state lies, for n corners and k body
    coordinates: slices of the state vector."""

    def __init__(self, corners: int, coordinates: int) -> None:
        n, k = corners, coordinates
        self.corners, self.coordinates = n, k
        self.deflection = slice(0, n)
        self.rates = slice(n, n + k)
        self.tyre = slice(n + k, 2 * n + k)
        self.wheel = slice(2 * n + k, 3 * n + k)
        self.linear = 3 * n + k  # the linear model's states come first
        self.readings = CORNER_READINGS * n + k - 1  # the corners', then the gyro's
        self.offsets = slice(self.linear, self.linear + self.readings)  # one a reading
        self.force_error = slice(self.offsets.stop, self.offsets.stop + n)
        self.size = self.force_error.stop


def body_model(config, force_noise: float = FORCE_NOISE) -> KalmanModel:
    """The filter's discrete model for a half or full car configuration
    (:class:`~mr_suspension_env.envs.body_spec.BodyCarConfig`)."""
    from filterpy.common import van_loan_discretization
    from scipy import signal

    a_lin, b_lin, *_ = config.linear_state_space(reference_damping(config.damper))
    n, levers = config.corners, config.levers
    at = Layout(n, config.coordinates)
    k, size, spec = at.coordinates, at.size, config.sensors
    forces, roads = b_lin[:, :n], b_lin[:, n:]
    a = np.zeros((size, size))
    a[: at.linear, : at.linear] = a_lin
    a[: at.linear, at.force_error] = forces  # each force error acts where its force does
    a[at.force_error, at.force_error] = -np.eye(n) / FORCE_TIME
    force = np.zeros((size, n))
    force[: at.linear] = forces
    # white noise inputs: the road velocity under each wheel, the offsets' drift, force errors
    offsets = np.maximum(np.r_[np.tile(spec.offset, n), np.full(k - 1, config.gyro_offset)], 1e-9)
    noise = np.zeros((size, n + at.readings + n))
    road = config.road.iso_road
    intensity = road_velocity_intensity(config.road if road is None else road)
    noise[: at.linear, :n] = roads * math.sqrt(intensity)
    noise[at.offsets, n : n + at.readings] = np.diag(offsets) / math.sqrt(OFFSET_TIME)
    noise[at.force_error, n + at.readings :] = np.eye(n) * force_noise * math.sqrt(2 / FORCE_TIME)
    f, q = van_loan_discretization(a, noise, config.control_period)
    _, b, *_ = signal.cont2discrete(
        (a, force, np.eye(size), np.zeros((size, n))), config.control_period, method="zoh"
    )
    # readings z = H x + D F: per corner the body (at the corner) and the wheel acceleration,
    # the deflection, then the gyro's rates; each with its offset
    h, d = np.zeros((at.readings, size)), np.zeros((at.readings, n))
    body_rows, wheel_rows = a[at.rates], a[at.wheel]
    for c in range(n):
        body, wheel, height = CORNER_READINGS * c + np.arange(CORNER_READINGS)
        h[body], d[body] = levers[c] @ body_rows, levers[c] @ forces[at.rates]
        h[wheel], d[wheel] = wheel_rows[c], forces[at.wheel][c]
        h[height, at.deflection.start + c] = 1.0
    for j in range(k - 1):
        h[CORNER_READINGS * n + j, at.rates.start + 1 + j] = 1.0
    h[:, at.offsets] = np.eye(at.readings)
    noises = np.r_[np.tile(spec.noise, n), np.full(k - 1, config.gyro_noise)]
    r = np.diag(np.maximum(noises, 1e-6) ** 2)  # exact sensors: a tiny floor keeps R > 0
    p0 = np.diag(np.r_[np.full(at.linear, 1e-12), offsets**2, np.full(n, force_noise**2)])
    return KalmanModel(f, b, h, d, q, r, p0)


class BodyForceInput:
    """The body model's force inputs [N] (N, corners): each damper's force at the estimated
    motion of its corner and its measured current, less the reference damping."""

    def __init__(self, config) -> None:
        n = config.corners
        self.at, self.levers = Layout(n, config.coordinates), config.levers
        self.ratio = np.repeat(config.axles.motion_ratio, n // 2)
        self.lo, self.hi = config.damper.current_range
        self.force = CompiledForce(config.damper)
        self.damping = reference_damping(config.damper)

    def corner_states(self, x: FloatArray) -> FloatArray:
        """Each corner's quarter-car state (N, corners, 4) from body estimates ``x``: the
        deflection, the body's velocity over the corner, the tyre deflection, the wheel's
        velocity (:data:`~mr_suspension_env.estimation.STATES`' first four)."""
        at = self.at
        body = x[:, at.rates] @ self.levers.T
        return np.stack([x[:, at.deflection], body, x[:, at.tyre], x[:, at.wheel]], axis=2)

    def __call__(self, x: FloatArray, current: FloatArray) -> FloatArray:
        corner = self.corner_states(x)
        d = self.ratio * corner[..., 0]
        v = self.ratio * (corner[..., 1] - corner[..., 3])
        i = np.clip(np.asarray(current, dtype=float), self.lo, self.hi).reshape(-1, 1)
        f = self.force(np.ascontiguousarray(d.ravel()), np.ascontiguousarray(v.ravel()),
                       np.ascontiguousarray(i), None)  # fmt: skip
        return f.reshape(d.shape) - self.damping * v


def body_estimator(config, n: int, force_noise: float = FORCE_NOISE) -> BatchEstimator:
    """The whole body's filter for N cars of ``config``."""
    return BatchEstimator(body_model(config, force_noise), BodyForceInput(config), n)


def body_readings(
    corner_sensors: list[FloatArray], gyro: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The filter's readings (N, 3 corners + gyro) and the coils' currents (N, corners) from
    each corner's scaled "sensors" observation (N, 5) and the gyro's readings [rad/s]."""
    parts = [readings(sensors) for sensors in corner_sensors]
    z = np.hstack([*(reading for reading, _ in parts), gyro])
    return z, np.column_stack([current for _, current in parts])


def body_kalman_observation(
    force: BodyForceInput, x: FloatArray, corner_sensors: list[FloatArray]
) -> list[FloatArray]:
    """Each corner's "kalman" entries (N, 7) (the quarter car's, in its order and scales)
    from the body estimates ``x`` and the corner's scaled "sensors" observation."""
    corner = force.corner_states(x)
    return [kalman_observation(corner[:, c], sensors) for c, sensors in enumerate(corner_sensors)]
