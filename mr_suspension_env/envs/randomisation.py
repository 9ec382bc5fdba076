"""Domain randomisation: every episode of every car on its own draw of the car, the damper's
spread, the speed and the road class (``randomise=True``; off by default).

At each reset a car draws, from its own generator (the environment's ``np_random``, so the
episode's seed fixes the draw) and after its road and sensors (so that a seed gives the same
road realisation and sensor noise with and without randomisation):

* the vehicle's sprung mass, spring rate, tyre rate and motion ratio, and the damper's force
  scale (:attr:`~mr_suspension_env.vehicle.QuarterCarParams.damper_force_scale`) and coil time
  constant: each the design value times a factor uniform on [1 - spread, 1 + spread];
* the speed [m/s], uniform on ``speed``, and the ISO 8608 road class, uniform over
  ``road_classes`` (the filter road only: ``road="iso8608"``).

The default spreads are what a fleet and its load cases span, not measured figures of one
car: sprung mass +-20 % (a corner's share of a passenger car from empty to full load; the
model-mismatch table of ``compare --robustness`` tests the same +-20 %), spring rate +-15 %
and tyre rate +-10 % (production tolerances, tyre pressure and wear), motion ratio +-5 %
(mounting geometry), the damper's force +-15 % (unit-to-unit spread and temperature of MR
dampers) and its coil time constant +-30 %; speeds from 10 to 30 m/s and classes B to D, the
range of the benchmark's scenarios. Set a spread to 0, ``speed`` or ``road_classes`` to None
to hold that value at the environment's own.

The controller's side knows none of this: the Kalman filter, the inverse damper model and
every design keep the environment's nominal car, as on a real car that does not know its load.
The values a car drew are in the reset's ``info`` and its episode metrics, each under
``randomised_<name>`` (:data:`DRAWN`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mr_suspension_env.roads import ISO8608Road
from mr_suspension_env.roads.iso8608 import ISO8608_CLASSES
from mr_suspension_env.sensors import resolve_spec

#: The vehicle parameters a randomisation scales, in the order they are drawn.
SCALED = (
    "sprung_mass",
    "spring_stiffness",
    "tyre_stiffness",
    "motion_ratio",
    "damper_force_scale",
    "coil_time_constant",
)
#: Everything a car draws, in the order of its draws: the scaled parameters, speed, road class.
DRAWN = (*SCALED, "speed", "road_class")
PREFIX = "randomised_"


@dataclass(frozen=True)
class Randomisation:
    """The distributions of a randomised episode (see the module docstring): relative spreads
    of the scaled vehicle parameters, the speed range [m/s] and the road classes."""

    sprung_mass: float = 0.2
    spring_stiffness: float = 0.15
    tyre_stiffness: float = 0.1
    motion_ratio: float = 0.05
    damper_force_scale: float = 0.15
    coil_time_constant: float = 0.3
    speed: tuple[float, float] | None = (10.0, 30.0)
    road_classes: tuple[str, ...] | None = ("B", "C", "D")

    def __post_init__(self) -> None:
        for name in SCALED:
            spread = getattr(self, name)
            if not (_number(spread) and 0 <= spread < 1):
                raise ValueError(
                    f"Randomisation.{name} is a relative spread in [0, 1); got {spread!r}"
                )
            object.__setattr__(self, name, float(spread))
        if self.speed is not None:
            speeds = self.speed
            if not (
                isinstance(speeds, tuple | list) and len(speeds) == 2
                and all(_number(s) for s in speeds) and 0 < speeds[0] <= speeds[1]
            ):  # fmt: skip
                raise ValueError(
                    f"Randomisation.speed is (low, high) with 0 < low <= high [m/s], or None; "
                    f"got {self.speed!r}"
                )
            object.__setattr__(self, "speed", (float(speeds[0]), float(speeds[1])))
        if self.road_classes is not None:
            classes = self.road_classes
            if not (
                isinstance(classes, tuple | list) and classes
                and all(c in ISO8608_CLASSES for c in classes) and len(set(classes)) == len(classes)
            ):  # fmt: skip
                raise ValueError(
                    f"Randomisation.road_classes are distinct ISO 8608 classes of "
                    f"{list(ISO8608_CLASSES)} (a tuple, at least one), or None; "
                    f"got {self.road_classes!r}"
                )
            object.__setattr__(self, "road_classes", tuple(classes))

    @property
    def draws_road(self) -> bool:
        return self.speed is not None or self.road_classes is not None

    def draw(self, config, rng: np.random.Generator) -> dict[str, Any]:
        """One car's values (the names of :data:`DRAWN`) around the EnvConfig ``config``. Every
        value is drawn even where it is held, so that changing one spread leaves the others'
        draws as they were."""
        vehicle, road = config.vehicle, config.road
        factors = rng.uniform(-1.0, 1.0, len(SCALED))
        values: dict[str, Any] = {
            name: float(getattr(vehicle, name) * (1.0 + getattr(self, name) * factor))
            for name, factor in zip(SCALED, factors, strict=True)
        }
        u_speed, u_class = rng.uniform(0.0, 1.0, 2)
        if self.speed is None:
            values["speed"] = getattr(road, "speed", math.nan)
        else:
            values["speed"] = float(self.speed[0] + u_speed * (self.speed[1] - self.speed[0]))
        if self.road_classes is None:
            values["road_class"] = getattr(road, "road_class", "")
        else:
            classes = self.road_classes
            values["road_class"] = classes[min(int(u_class * len(classes)), len(classes) - 1)]
        return values

    def apply(self, config, values: Mapping[str, Any]):
        """The EnvConfig of a car that drew ``values`` (from :meth:`draw`)."""
        vehicle = dataclasses.replace(config.vehicle, **{name: values[name] for name in SCALED})
        road = config.road
        if self.draws_road:
            road = ISO8608Road(values["road_class"], values["speed"], road.n_min, road.n_max)
        return dataclasses.replace(config, vehicle=vehicle, road=road)

    def check(self, config) -> None:
        """Refuse a configuration this randomisation cannot vary (ValueError)."""
        if not self.draws_road:
            return
        if type(config.road) is not ISO8608Road:
            raise ValueError(
                "randomising the speed or the road class needs the ISO 8608 filter road "
                f"(road='iso8608'); got {type(config.road).__name__}: set speed=None and "
                "road_classes=None in the randomisation to keep this road"
            )
        if config.preview is not None:
            raise ValueError(
                "the road-preview sensor reads one road for all cars: randomise without the "
                "speed and the road class (speed=None, road_classes=None) to use it"
            )


def _number(value: Any) -> bool:
    """A finite real number (not a bool)."""
    real = int | float | np.integer | np.floating
    return isinstance(value, real) and not isinstance(value, bool) and math.isfinite(value)


def make_randomisation(
    spec: bool | Randomisation | Mapping[str, Any] | None,
) -> Randomisation | None:
    """The randomisation of an environment argument: False or None (none), True (the
    defaults), a Randomisation, or a dict of its fields (the rest default)."""
    flags = {None: None, False: None, True: Randomisation()}
    return resolve_spec(Randomisation, spec, flags, "randomisation", "randomise")


def info(values: Mapping[str, Any]) -> dict[str, Any]:
    """The drawn values under their ``info`` and episode-metrics names."""
    return {PREFIX + name: values[name] for name in DRAWN}
