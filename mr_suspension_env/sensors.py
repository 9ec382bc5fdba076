"""The sensors a semi-active suspension has: body and wheel accelerometers, a height sensor.

Each reading is the true value plus an offset drawn once per episode (calibration residue,
mounting) plus white noise drawn at every reading. The sensors are read once per control
period, at its end (the observation's time), so the sample rate is the control rate (100 Hz by
default); the height sensor's rate is its difference over the period, what a controller
without a velocity sensor gets. The compiled core adds the noise
(:func:`mr_suspension_env.engine.observe.measure`); the noise and the offsets come from the
environment's ``np_random``, so a seed fixes them as it fixes the road.

Default values and where they come from (standard deviations; white noise over the 50 Hz
Nyquist band of a 100 Hz reading, i.e. noise density x sqrt(50 Hz x pi/2) for a first-order
anti-alias filter at 50 Hz):

* body accelerometer: an automotive MEMS accelerometer of +-2 g range such as the Analog
  Devices ADXL103/ADXL203 (data sheet: noise density 110 ug/sqrt(Hz)): 0.01 m/s^2; offset
  0.05 m/s^2 (5 mg, what remains after a zero-g calibration of a +-25 mg part, assumed);
* wheel (hub) accelerometer: a +-35-50 g part such as the ADXL78 (data sheet: noise density
  1.1 mg/sqrt(Hz)): 0.1 m/s^2; offset 0.5 m/s^2 (50 mg, assumed);
* height sensor: a production chassis-level sensor (a Hall-effect angle sensor on a lever;
  resolution of a 12-bit output over about 200 mm of travel, 0.05 mm, and electrical noise):
  0.2 mm; offset 1 mm (the mounting tolerance, assumed).

``sensor_noise=False`` gives exact readings (offsets and noise zero); a :class:`SensorSpec` or
a dict of its fields changes them.

The road-preview sensor (``preview=True``, off by default; :class:`PreviewSpec`) reads the road
elevation ahead of the wheel, as a camera or a scanning lidar in front of the car does: at
``points`` times ahead evenly spaced from 0 to ``horizon`` (0.5 s: 10 m at 20 m/s), that is
at the distances speed x time ahead. Each reading carries white noise of ``noise`` (1 mm,
assumed: the order of a lidar's range noise over a footprint on the road, after the car's
own motion is taken out); ``noise=0`` gives the exact elevations.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from mr_suspension_env.base.records import P

#: The largest noise or offset standard deviation a sensor may have [SI units]: beyond it the
#: reading is noise alone (and a huge one overflows the readings).
MAX_SPREAD = 1e3
#: The most readings a road-preview sensor may take (a lidar samples finer still; beyond this
#: the readings only cost memory and time).
MAX_POINTS = 1000


@dataclass(frozen=True)
class SensorSpec:
    """Noise and offset standard deviations of the three sensors (SI units)."""

    body_noise: float = 0.01  # m/s^2, white noise per reading
    body_offset: float = 0.05  # m/s^2, drawn once per episode
    wheel_noise: float = 0.1  # m/s^2
    wheel_offset: float = 0.5  # m/s^2
    height_noise: float = 2e-4  # m
    height_offset: float = 1e-3  # m

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            number = isinstance(value, int | float | np.integer | np.floating)
            if isinstance(value, bool) or not (number and 0 <= value <= MAX_SPREAD):
                raise ValueError(
                    f"SensorSpec.{f.name} must be a number from 0 to {MAX_SPREAD:g} (SI units); "
                    f"got {value!r}"
                )
            object.__setattr__(self, f.name, float(value))

    @property
    def noise(self) -> np.ndarray:
        """White-noise standard deviations: body, wheel [m/s^2], height [m]."""
        return np.array([self.body_noise, self.wheel_noise, self.height_noise])

    @property
    def offset(self) -> np.ndarray:
        """Offset standard deviations, in the same order."""
        return np.array([self.body_offset, self.wheel_offset, self.height_offset])


#: Exact readings.
EXACT = SensorSpec(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def resolve_spec(cls, spec: Any, flags: dict, noun: str, argument: str) -> Any:
    """The ``cls`` of an environment argument (the sensors, the preview, the randomisation):
    the value ``flags`` gives True, False or None, a ``cls``, or a dict of its fields (the
    rest default)."""
    for flag, value in flags.items():
        if spec is flag:
            return value
    if isinstance(spec, cls):
        return spec
    if isinstance(spec, Mapping):
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(spec) - known)
        if unknown:
            raise ValueError(f"unknown {noun} field(s) {unknown}; the fields are {sorted(known)}")
        return cls(**spec)
    raise TypeError(
        f"{argument} must be True, False, a {cls.__name__} or a dict of its fields; got {spec!r}"
    )


def make_sensors(spec: bool | SensorSpec | Mapping[str, Any] | None) -> SensorSpec:
    """The sensor model of an environment argument: True or None (the defaults), False (exact
    readings), a SensorSpec, or a dict of SensorSpec fields (the rest default)."""
    flags = {None: SensorSpec(), True: SensorSpec(), False: EXACT}
    return resolve_spec(SensorSpec, spec, flags, "sensor", "sensor_noise")


@dataclass(frozen=True)
class PreviewSpec:
    """The road-preview sensor: ``points`` readings of the elevation from 0 to ``horizon`` [s]
    ahead of the wheel, each with white noise of ``noise`` [m]."""

    horizon: float = 0.5  # s
    points: int = 21
    noise: float = 1e-3  # m

    def __post_init__(self) -> None:
        real = int | float | np.integer | np.floating
        if isinstance(self.horizon, bool) or not (
            isinstance(self.horizon, real) and 0 < self.horizon <= 10
        ):
            raise ValueError(f"PreviewSpec.horizon must lie in (0, 10] s; got {self.horizon!r}")
        if isinstance(self.points, bool) or not (
            isinstance(self.points, int | np.integer) and 2 <= self.points <= MAX_POINTS
        ):
            raise ValueError(
                f"PreviewSpec.points must be an integer from 2 to {MAX_POINTS}; got {self.points!r}"
            )
        if isinstance(self.noise, bool) or not (
            isinstance(self.noise, real) and 0 <= self.noise <= MAX_SPREAD
        ):
            raise ValueError(
                f"PreviewSpec.noise must lie in [0, {MAX_SPREAD:g}] m; got {self.noise!r}"
            )
        object.__setattr__(self, "horizon", float(self.horizon))
        object.__setattr__(self, "points", int(self.points))
        object.__setattr__(self, "noise", float(self.noise))

    @property
    def times(self) -> np.ndarray:
        """The times ahead [s] of the readings."""
        return np.linspace(0.0, self.horizon, self.points)


def make_preview(spec: bool | PreviewSpec | Mapping[str, Any] | None) -> PreviewSpec | None:
    """The preview sensor of an environment argument: False or None (none), True (the
    defaults), a PreviewSpec, or a dict of its fields (the rest default)."""
    flags = {None: None, False: None, True: PreviewSpec()}
    return resolve_spec(PreviewSpec, spec, flags, "preview", "preview")


def pack(p: np.ndarray, spec: SensorSpec) -> None:
    """Write the noise levels into the core's parameter vector."""
    p[P.sensor_noise : P.sensor_noise + 3] = spec.noise


def draw(spec: SensorSpec, rng: np.random.Generator) -> tuple[int, np.ndarray]:
    """A new episode's sensor noise key and offsets, from ``rng``."""
    key = int(rng.integers(0, 2**63, dtype=np.int64))
    return key, spec.offset * rng.standard_normal(3)
