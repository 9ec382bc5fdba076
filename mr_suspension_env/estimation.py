"""State estimation from the car's sensors: a Kalman filter on the linear quarter car.

The model is :func:`mr_suspension_env.vehicle.linear_state_space` with a reference linear
damper in its dynamics and the rest of the damper force as a known input, discretised exactly
over the control period (zero-order hold of the input), and three sensor offsets as constant
states:

    x = (d, v_s, z_u - z_r, v_u, b_body, b_wheel, b_height, F_error)

* process noise: the road's vertical velocity, white for an ISO 8608 road (a displacement PSD
  of n^-2 makes the velocity PSD flat: 4 pi^2 G_d(n0) n0^2 V one-sided, so an intensity of
  2 pi^2 G_d(n0) n0^2 V [m^2/s]), the offsets' slow random walk, and the error of the force
  input, which is a state of its own (the damper model evaluated at the estimate is not the
  true force, and its error is correlated in time: ``force_error``, first-order Markov). The
  discrete covariance is Van Loan's (filterpy's ``van_loan_discretization``);
* the force input: the damper model at the estimated motion and the measured coil current
  (through the damper's compiled force, :class:`~mr_suspension_env.engine.inverse.CompiledForce`),
  less the reference damper's force. Why the split: the input is held over a period, and
  the whole damper force held for 10 ms is an explicit step of a stiff damper (about 40 kN s/m
  at 0.8 A on a 50 kg wheel), which diverges; with the damper's secant at mid-range in the
  exactly discretised dynamics only the remainder is explicit;
* measurements: the two accelerometers and the height sensor. The body and the wheel
  acceleration depend on the force directly (z = H x + D F + noise); filterpy's update has no
  feed-through term, so the filter passes z - D F.

:class:`KalmanEstimator` runs filterpy's ``KalmanFilter`` for one car (the wrapper
:class:`~mr_suspension_env.wrappers.KalmanObservation` uses it). :class:`BatchEstimator`,
which the environments use, runs the same filter for any number of cars at once
(:func:`quarter_car_estimator`; the half and full car's filter of the whole body,
:mod:`mr_suspension_env.body_estimation`, is the same class on a larger model): the gains
of a linear filter do not depend on the readings, so the cars share one table of filterpy's
gains indexed by each car's updates since its reset (:class:`GainSchedule`); the two agree at
every step (tested).

Why linear: the only nonlinearity the filter sees is the damper force, and it enters as a
known input; the bump stops and tyre lift-off, which the linear model leaves out, are rare on
the default road. An extended filter (the force's state Jacobian in the transition) has not
been tried; the ANFIS's Jacobian is steep and changes abruptly near zero velocity, where the
linear filter's force error comes from.
"""

from __future__ import annotations

import functools
import math
from collections import namedtuple
from typing import NamedTuple

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.inverse import CompiledForce
from mr_suspension_env.engine.outputs import observation_table
from mr_suspension_env.roads.iso8608 import ISO8608_CLASSES, ISO8608_N0, ISO8608Base
from mr_suspension_env.vehicle import linear_state_space

#: The filter's state, in order.
STATES = (
    "suspension_deflection",
    "body_velocity",
    "tyre_deflection",
    "wheel_velocity",
    "body_offset",
    "wheel_offset",
    "height_offset",
    "force_error",
)
#: The column of each state in an estimate.
X = namedtuple("KalmanState", STATES)(*range(len(STATES)))
#: The readings the filter updates with, in order: the quantities of the "sensors" observation.
READINGS = ("measured_body_acceleration", "measured_wheel_acceleration", "measured_deflection")
#: The error of the damper model's force at the estimate [N, standard deviation] and its
#: correlation time [s], a first-order Markov state of the filter that the body accelerometer
#: sees through the force's feed-through. Chosen so that the normalised innovation squared
#: of the default ride (ANFIS, 0 A, default sensors) averages 3, its expectation for three
#: measurements (``tests/test_estimation.py``); a smaller error (300 N, 5 ms) estimates the
#: body velocity better, but the filter is then overconfident (NIS 3.4).
FORCE_NOISE = 1000.0
FORCE_TIME = 0.1
#: The offsets are modelled as random walks that wander by their own standard deviation in
#: this time [s] (a slow drift; in the environment they are constant over an episode). A
#: finite time lets the gains converge (in about 500 s), so the gain table of
#: :class:`GainSchedule` ends; the filter still learns the offsets within an episode because
#: its gains start large after a reset and shrink as it learns them. (A steady-state gain
#: alone learns the offsets only if they drift within about 20 s, and then estimates the body
#: velocity worse: 0.54 of the naive error instead of 0.42 in ``tests/test_estimation.py``.)
OFFSET_TIME = 1000.0


def reference_damping(damper) -> float:
    """The linear part of the damper that the model carries in its dynamics [N s/m, damper
    axis]: the secant of the force at 50 mm/s, mid-stroke, mid-range current."""
    lo, hi = damper.current_range
    v = 0.05
    force = CompiledForce(damper)  # in the sliding state of v, where the model has states
    return (
        float(force(np.zeros(1), np.full(1, v), np.full((1, 1), 0.5 * (lo + hi)), None)[0, 0]) / v
    )


class KalmanModel(NamedTuple):
    """A filter's discrete model, n states, m damper forces, k readings (the quarter car's:
    8, 1, 3; a body's: :func:`mr_suspension_env.body_estimation.body_model`)."""

    f: FloatArray  # state transition over one control period (n, n)
    b: FloatArray  # damper force input (n, m)
    h: FloatArray  # measurement (k, n): here body, wheel acceleration [m/s^2], height [m]
    d: FloatArray  # feed-through of the forces (k, m)
    q: FloatArray  # discrete process noise (n, n)
    r: FloatArray  # measurement noise (k, k)
    p0: FloatArray  # covariance at a reset (the car at rest, the offsets unknown)


#: The road a filter is designed for when the environment's road is not an ISO 8608 one (a
#: bump, a sine, a profile): a car's filter does not know the road ahead, so it keeps the
#: process noise of the default road, class C, at the road's speed (20 m/s if it has none).
DESIGN_ROAD_CLASS = "C"
DESIGN_SPEED = 20.0


def road_velocity_intensity(road) -> float:
    """White-noise intensity [m^2/s] of the road's vertical velocity: for an ISO 8608 road its
    class at its speed, for any other road the design road's (:data:`DESIGN_ROAD_CLASS`)."""
    if isinstance(road, ISO8608Base):
        g0, speed = road.g0, road.speed
    else:
        g0 = ISO8608_CLASSES[DESIGN_ROAD_CLASS]
        speed = float(getattr(road, "speed", DESIGN_SPEED))
    return 2 * math.pi**2 * g0 * ISO8608_N0**2 * speed


def discrete_model(config, force_noise: float = FORCE_NOISE) -> KalmanModel:
    """The filter's model for an environment configuration (``EnvConfig``)."""
    from filterpy.common import van_loan_discretization
    from scipy import signal

    vehicle, dt, spec = config.vehicle, config.control_period, config.sensors
    a4, b4, *_ = linear_state_space(vehicle, reference_damping(config.damper))
    n = len(STATES)
    a = np.zeros((n, n))
    a[:4, :4] = a4
    force, road = np.zeros((n, 1)), np.zeros((n, 1))
    force[:4, 0], road[:4, 0] = b4[:, 0], b4[:, 1]
    a[:4, 7] = b4[:, 0]  # the force error acts where the force does
    a[7, 7] = -1.0 / FORCE_TIME
    drift = np.zeros((n, 3))
    drift[4:7] = np.diag(np.maximum(spec.offset, 1e-9)) / math.sqrt(OFFSET_TIME)
    error = np.zeros((n, 1))
    error[7, 0] = force_noise * math.sqrt(2.0 / FORCE_TIME)  # stationary sd: force_noise
    noise_in = np.hstack([road * math.sqrt(road_velocity_intensity(config.road)), drift, error])
    f, q = van_loan_discretization(a, noise_in, dt)
    _, b, *_ = signal.cont2discrete((a, force, np.eye(n), np.zeros((n, 1))), dt, method="zoh")
    h = np.zeros((3, n))
    h[0, :4], h[1, :4], h[2, 0] = a4[1], a4[3], 1.0
    h[0, 4] = h[1, 5] = h[2, 6] = 1.0
    h[0, 7], h[1, 7] = b4[1, 0], b4[3, 0]
    d = np.array([[b4[1, 0]], [b4[3, 0]], [0.0]])
    r = np.diag(np.maximum(spec.noise, 1e-6) ** 2)  # exact sensors: a tiny floor keeps R > 0
    p0 = np.diag(np.r_[np.full(4, 1e-12), np.maximum(spec.offset, 1e-9) ** 2, force_noise**2])
    return KalmanModel(f, b, h, d, q, r, p0)


class _ForceInput:
    """The model's force input [N]: the damper force at the estimated motion and the measured
    current, less the reference damping the model's dynamics already carry."""

    def __init__(self, config) -> None:
        self.ratio = config.vehicle.motion_ratio
        self.lo, self.hi = config.damper.current_range
        self.force = CompiledForce(config.damper)
        self.damping = reference_damping(config.damper)

    def __call__(self, x: FloatArray, current: FloatArray) -> FloatArray:
        """The input (N, 1) at estimates ``x`` (N, 8) and currents (N,) [A]."""
        d = np.ascontiguousarray(self.ratio * x[:, X.suspension_deflection])
        v = np.ascontiguousarray(self.ratio * (x[:, X.body_velocity] - x[:, X.wheel_velocity]))
        i = np.clip(np.asarray(current, dtype=float).reshape(-1, 1), self.lo, self.hi)
        return self.force(d, v, np.ascontiguousarray(i), None) - self.damping * v[:, None]


class KalmanEstimator:
    """filterpy's KalmanFilter for one car: :meth:`reset` at rest, then :meth:`update` with
    each reading (body, wheel acceleration [m/s^2], height [m]) and the measured current [A]."""

    def __init__(self, config, force_noise: float = FORCE_NOISE) -> None:
        """``force_noise``: the force error's standard deviation [N] (:data:`FORCE_NOISE`)."""
        from filterpy.kalman import KalmanFilter

        self.model = discrete_model(config, force_noise)
        self.force = _ForceInput(config)
        self.kf = KalmanFilter(dim_x=len(STATES), dim_z=3, dim_u=1)
        self.kf.F, self.kf.B, self.kf.H = self.model.f, self.model.b, self.model.h
        self.kf.Q, self.kf.R = self.model.q, self.model.r
        self.reset()

    def reset(self) -> None:
        self.kf.x = np.zeros((len(STATES), 1))
        self.kf.P = self.model.p0.copy()
        self._current = 0.0

    def update(self, reading: FloatArray, current: float) -> FloatArray:
        """The estimate (8,) after one control period: predict with the force held over it
        (:func:`_held_force`), then correct with ``reading``."""
        kf = self.kf
        kf.predict(u=held_force(self.model, self.force, kf.x.T, self._current, current).T)
        now = self.force(kf.x.T, current)
        kf.update(np.asarray(reading, dtype=float).reshape(3, 1) - self.model.d @ now.T)
        self._current = float(current)
        return kf.x[:, 0].copy()


def held_force(model, force, x, before, after) -> FloatArray:
    """The force input (N, m) over a period: the mean of the force at its start (the
    estimate, the currents then) and at its end (the state that force predicts, the currents
    now), a trapezoid rather than the start value held, which lags the damper by half a
    period. ``force(x, currents)`` is the input at estimates x (N, n)."""
    start = force(x, before)
    end = force(x @ model.f.T + start @ model.b.T, after)
    return 0.5 * (start + end)


def steady_state_gain(model: KalmanModel) -> tuple[FloatArray, FloatArray]:
    """The Kalman gain (n, k) the filter converges to (its discrete Riccati equation) and the
    innovation covariance S (k, k) there."""
    from scipy import linalg

    prior = linalg.solve_discrete_are(model.f.T, model.h.T, model.q, model.r)
    s = model.h @ prior @ model.h.T + model.r
    return prior @ model.h.T @ np.linalg.inv(s), s


class GainSchedule:
    """The gains of filterpy's filter at its k-th update after a reset, k = 0, 1, ...

    For a linear model the covariance, and so the gain, does not depend on the readings: N
    cars can share one table, each indexed by its updates since its own reset. The table is
    filterpy's own iteration (``predict`` and ``update``), grown in blocks as cars age, and it
    ends where the gain is within :data:`CONVERGED` of the steady-state gain
    (:func:`steady_state_gain`), which then serves every later update (after about 500 s with
    the default model; an episode of 20 s uses its first 2,000 entries).
    """

    CONVERGED = 1e-6  # relative to the largest gain entry
    BLOCK = 500

    def __init__(self, model: KalmanModel) -> None:
        from filterpy.kalman import KalmanFilter

        try:
            self.steady, self.steady_covariance = steady_state_gain(model)
        except (np.linalg.LinAlgError, ValueError):
            # scipy's Riccati solver fails for nearly exact sensors on rough roads (its
            # pencil's eigenvalues near the unit circle); the table then runs filterpy's
            # iteration until its gain stops changing, the same fixed point reached directly
            self.steady = self.steady_covariance = None
        readings, states = model.h.shape
        self._kf = KalmanFilter(dim_x=states, dim_z=readings)
        self._kf.F, self._kf.H, self._kf.Q, self._kf.R = model.f, model.h, model.q, model.r
        self._kf.P = model.p0.copy()
        self.gains = np.zeros((0, states, readings))
        self.covariances = np.zeros((0, readings, readings))  # innovation covariance S
        self.complete = False

    def _grow(self) -> None:
        kf, zero = self._kf, np.zeros((self._kf.dim_z, 1))
        gains, covariances = [], []
        for _ in range(self.BLOCK):
            previous = kf.K.copy() if len(self.gains) or gains else None
            kf.predict()
            kf.update(zero)
            gains.append(kf.K.copy())
            covariances.append(kf.S.copy())
            # the end: near the Riccati solution, or, without one, where the gain stops moving
            target = self.steady if self.steady is not None else previous
            if (
                target is not None
                and np.abs(kf.K - target).max() <= self.CONVERGED * np.abs(kf.K).max()
            ):
                if self.steady is None:
                    self.steady, self.steady_covariance = kf.K.copy(), kf.S.copy()
                gains.append(self.steady)
                covariances.append(self.steady_covariance)
                self.complete = True
                break
        self.gains = np.concatenate([self.gains, gains])
        self.covariances = np.concatenate([self.covariances, covariances])

    def __call__(self, updates: np.ndarray) -> tuple[FloatArray, FloatArray]:
        """The gains (N, n, k) and innovation covariances (N, k, k) of cars at their
        ``updates``-th update since a reset (0 for the first)."""
        while not self.complete and len(self.gains) <= updates.max():
            self._grow()
        index = np.minimum(updates, len(self.gains) - 1)
        return self.gains[index], self.covariances[index]


class BatchEstimator:
    """filterpy's filter for N cars at once (arrays (N, ...)) on a discrete ``model`` with
    its ``force`` input (``force(x, currents)`` (N, m) at estimates x (N, n)): one gain table
    (:class:`GainSchedule`) for all. With the quarter car's model and input
    (:func:`quarter_car_estimator`) each car's estimate equals a :class:`KalmanEstimator`
    reset with it (tested)."""

    def __init__(self, model: KalmanModel, force, n: int) -> None:
        self.model, self.force = model, force
        self.schedule = GainSchedule(model)
        (readings, states), inputs = model.h.shape, model.b.shape[1]
        self.x = np.zeros((n, states))
        self.innovation = np.zeros((n, readings))  # of the last update
        self.innovation_covariance = np.zeros((n, readings, readings))  # S of the last update
        self._updates = np.zeros(n, dtype=np.int64)  # since each car's reset
        self._current = np.zeros((n, inputs))

    def reset(self, cars: np.ndarray | slice = slice(None)) -> None:
        self.x[cars] = 0.0
        self._current[cars] = 0.0
        self._updates[cars] = 0

    def update(self, readings: FloatArray, current: FloatArray) -> FloatArray:
        """The estimates (N, n) after one control period: ``readings`` (N, k) and the
        measured currents [A] (N,) or (N, m)."""
        m = self.model
        held = held_force(m, self.force, self.x, self._current, current)
        self.x = self.x @ m.f.T + held @ m.b.T
        now = self.force(self.x, current)
        innovation = readings - now @ m.d.T - self.x @ m.h.T
        gain, self.innovation_covariance = self.schedule(self._updates)
        self.innovation = innovation
        self.x = self.x + np.einsum("nij,nj->ni", gain, innovation)
        self._current = np.asarray(current, dtype=float).reshape(self._current.shape).copy()
        self._updates += 1
        return self.x


def quarter_car_estimator(config, n: int, force_noise: float = FORCE_NOISE) -> BatchEstimator:
    """The quarter car's filter (:func:`discrete_model`) for N cars of ``config``."""
    return BatchEstimator(discrete_model(config, force_noise), _ForceInput(config), n)


@functools.cache
def _scales(mode: str) -> FloatArray:
    """The observation scales of ``mode``."""
    return np.array([scale for _, _, scale in observation_table(mode)])


@functools.cache
def _columns(mode: str) -> dict[str, int]:
    """The column of each quantity in an observation of ``mode``."""
    return {name: k for k, (name, _, _) in enumerate(observation_table(mode))}


def kalman_observation(
    x: FloatArray, sensors: FloatArray, wk: FloatArray | None = None
) -> FloatArray:
    """The "kalman" observations (N, 7) (outputs.ESTIMATED_OBSERVATIONS) from estimates ``x``
    (N, 8, or N, 4: the states the mode shows) and "sensors" observations (N, 5): each entry
    of the mode's table from the readings or the estimate of that name; with the Wk states
    ``wk`` (N, 6) of :class:`~mr_suspension_env.weighting.WeightingStates`, the "kalman-wk"
    observations (N, 13)."""
    mode = "kalman" if wk is None else "kalman-wk"
    raw = sensors * _scales("sensors")
    read = _columns("sensors")

    def value(name: str) -> FloatArray:
        if name in read:
            return raw[:, read[name]]
        if name in STATES:
            return x[:, getattr(X, name)]
        return wk[:, int(name.removeprefix("wk_state_")) - 1]

    return np.column_stack([value(name) for name in _columns(mode)]) / _scales(mode)


def readings(sensors: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The :data:`READINGS` (N, 3) and the coil current (N,) from scaled "sensors"
    observations (N, 5)."""
    raw = sensors * _scales("sensors")
    columns = _columns("sensors")
    return raw[:, [columns[name] for name in READINGS]], raw[:, columns["current"]]
