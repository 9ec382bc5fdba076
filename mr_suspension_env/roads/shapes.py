"""Deterministic roads: a bump, a pothole, a sine, a chirp and a recorded profile."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import P
from mr_suspension_env.roads.base import FloatArray, Road, SpatialRoad, _positive, _times


class BumpRoad(SpatialRoad):
    """A single (1 - cos) bump of ``height`` [m] and ``length`` [m] starting at ``start`` [m].

    A negative height makes a rounded pothole of that depth (see :class:`PotholeRoad`).
    """

    name = "bump"

    def __init__(
        self, height: float = 0.05, length: float = 0.5, speed: float = 10.0, start: float = 5.0
    ) -> None:
        super().__init__(speed)
        self.height = float(height)
        self.length = _positive("length [m]", length)
        self.start = float(start)

    def profile(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        phase = 2 * math.pi * (x - self.start) / self.length
        inside = (x >= self.start) & (x <= self.start + self.length)
        z = np.where(inside, 0.5 * self.height * (1 - np.cos(phase)), 0.0)
        slope = np.where(inside, math.pi * self.height / self.length * np.sin(phase), 0.0)
        return z, slope


class PotholeRoad(BumpRoad):
    """A rounded pothole: a (1 - cos) dip of ``depth`` [m] over ``length`` [m]."""

    name = "pothole"

    def __init__(
        self, depth: float = 0.05, length: float = 0.4, speed: float = 10.0, start: float = 5.0
    ) -> None:
        super().__init__(-abs(float(depth)), length, speed, start)


class SineRoad(Road):
    """z_r = amplitude * sin(2 pi f t), a pure tone in time (for frequency responses)."""

    name = "sine"

    def __init__(self, amplitude: float = 0.01, frequency: float = 1.0) -> None:
        self.amplitude = float(amplitude)
        self.frequency = _positive("frequency [Hz]", frequency)

    def elevation(self, t: ArrayLike) -> FloatArray:
        return self.amplitude * np.sin(2 * math.pi * self.frequency * _times(t))

    def velocity(self, t: ArrayLike) -> FloatArray:
        omega = 2 * math.pi * self.frequency
        return self.amplitude * omega * np.cos(omega * _times(t))


class ChirpRoad(Road):
    """A linear chirp z_r = A sin(phi(t)) from f0 to f1 [Hz] over ``duration`` [s], then f1."""

    name = "chirp"

    def __init__(
        self, amplitude: float = 0.01, f0: float = 0.5, f1: float = 20.0, duration: float = 20.0
    ) -> None:
        self.amplitude = float(amplitude)
        self.f0 = _positive("f0 [Hz]", f0)
        self.f1 = _positive("f1 [Hz]", f1)
        self.duration = _positive("duration [s]", duration)

    def _phase(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        rate = (self.f1 - self.f0) / self.duration
        tc = np.minimum(t, self.duration)
        phase = 2 * math.pi * (self.f0 * tc + 0.5 * rate * tc**2 + self.f1 * (t - tc))
        frequency = np.where(t < self.duration, self.f0 + rate * tc, self.f1)
        return phase, frequency

    def elevation(self, t: ArrayLike) -> FloatArray:
        return self.amplitude * np.sin(self._phase(_times(t))[0])

    def velocity(self, t: ArrayLike) -> FloatArray:
        phase, frequency = self._phase(_times(t))
        return self.amplitude * 2 * math.pi * frequency * np.cos(phase)


class ProfileRoad(SpatialRoad):
    """A recorded profile: elevation [m] at increasing distances [m], linearly interpolated.

    Beyond the last point the road stays at its last elevation.
    """

    name = "profile"

    def __init__(self, distance: ArrayLike, elevation: ArrayLike, speed: float = 20.0) -> None:
        super().__init__(speed)
        x = np.asarray(distance, dtype=float)
        z = np.asarray(elevation, dtype=float)
        if x.ndim != 1 or x.shape != z.shape or x.size < 2:
            raise ValueError(
                f"a profile needs two 1-D arrays of equal length >= 2; got {x.shape} and {z.shape}"
            )
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise ValueError("a profile must hold finite distances and elevations")
        if np.any(np.diff(x) <= 0):
            raise ValueError("profile distances must be strictly increasing")
        self.distance, self.z = x, z
        self._slope = np.diff(z) / np.diff(x)

    @classmethod
    def from_csv(cls, path: str | Path, speed: float = 20.0) -> ProfileRoad:
        """Read a CSV with a header row and the columns ``distance`` [m] and ``elevation`` [m]."""
        path = Path(path)
        with path.open(newline="") as handle:
            reader = csv.DictReader(handle)
            if reader.fieldnames is None or not {"distance", "elevation"} <= set(reader.fieldnames):
                raise ValueError(
                    f"{path}: the CSV needs a header with 'distance' and 'elevation' columns "
                    f"(in metres); got {reader.fieldnames}"
                )
            try:
                rows = [(float(r["distance"]), float(r["elevation"])) for r in reader]
            except (TypeError, ValueError) as error:
                raise ValueError(
                    f"{path}: every distance and elevation must be a number ({error})"
                ) from None
        if not rows:
            raise ValueError(f"{path}: no data rows")
        x, z = np.array(rows).T
        try:
            return cls(x, z, speed)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None

    def profile(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        z = np.interp(x, self.distance, self.z)
        k = np.clip(np.searchsorted(self.distance, x, side="right") - 1, 0, self._slope.size - 1)
        inside = (x >= self.distance[0]) & (x < self.distance[-1])
        return z, np.where(inside, self._slope[k], 0.0)


# ------------------------------------------------------------------ kernel forms
# Each writes its parameters into the road block of the parameter vector (pack) and gives
# elevation [m] and velocity [m/s] at time t from them (at), the formulas of the classes above.
def pack_sine(p: np.ndarray, road: SineRoad) -> None:
    p[P.road : P.road + 2] = (road.amplitude, road.frequency)


@jit
def sine_at(p, t):
    amplitude, omega = p[P.road], 2 * math.pi * p[P.road + 1]
    return amplitude * math.sin(omega * t), amplitude * omega * math.cos(omega * t)


def pack_bump(p: np.ndarray, road: BumpRoad) -> None:
    p[P.road : P.road + 4] = (road.height, road.length, road.start, road.speed)


@jit
def bump_at(p, t):
    height, length, start, speed = p[P.road], p[P.road + 1], p[P.road + 2], p[P.road + 3]
    x = speed * t
    if x < start or x > start + length:
        return 0.0, 0.0
    phase = 2 * math.pi * (x - start) / length
    slope = math.pi * height / length * math.sin(phase)
    return 0.5 * height * (1 - math.cos(phase)), speed * slope


def pack_chirp(p: np.ndarray, road: ChirpRoad) -> None:
    p[P.road : P.road + 4] = (road.amplitude, road.f0, road.f1, road.duration)


@jit
def chirp_at(p, t):
    amplitude, f0, f1, duration = p[P.road], p[P.road + 1], p[P.road + 2], p[P.road + 3]
    rate = (f1 - f0) / duration
    tc = min(t, duration)
    phase = 2 * math.pi * (f0 * tc + 0.5 * rate * tc**2 + f1 * (t - tc))
    frequency = f0 + rate * tc if t < duration else f1
    return amplitude * math.sin(phase), amplitude * 2 * math.pi * frequency * math.cos(phase)
