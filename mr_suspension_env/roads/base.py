"""The road interface and the roads every other road builds on."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _times(t: ArrayLike) -> FloatArray:
    times = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(times)):
        raise ValueError("road times must be finite")
    return times


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number; got {value}")
    return value


class Road(ABC):
    """A road profile as seen by one tyre, in time."""

    name: str = "road"

    def reset(self, rng: np.random.Generator) -> None:  # noqa: B027 - deterministic roads
        """Draw a new realisation (random roads); deterministic roads ignore it."""

    @abstractmethod
    def elevation(self, t: ArrayLike) -> FloatArray:
        """Road elevation [m] under the tyre at times ``t`` [s]."""

    @abstractmethod
    def velocity(self, t: ArrayLike) -> FloatArray:
        """Vertical velocity [m/s] of the road under the tyre at times ``t`` [s]."""


class FlatRoad(Road):
    """A perfectly flat road."""

    name = "flat"

    def elevation(self, t: ArrayLike) -> FloatArray:
        return np.zeros_like(_times(t))

    def velocity(self, t: ArrayLike) -> FloatArray:
        return np.zeros_like(_times(t))


class SpatialRoad(Road):
    """A road given as elevation over distance x = speed * t (subclasses define the shape)."""

    def __init__(self, speed: float) -> None:
        self.speed = _positive("speed [m/s]", speed)

    @abstractmethod
    def profile(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Elevation [m] and slope [m/m] at distances ``x`` [m]."""

    def elevation(self, t: ArrayLike) -> FloatArray:
        return self.profile(self.speed * _times(t))[0]

    def velocity(self, t: ArrayLike) -> FloatArray:
        return self.speed * self.profile(self.speed * _times(t))[1]
