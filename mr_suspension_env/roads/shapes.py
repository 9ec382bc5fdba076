"""Deterministic roads: a bump, a pothole, a sine, a chirp and a recorded profile."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import P, offsets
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
        return bump.py_func(self.height, self.length, self.start, np.asarray(x, dtype=float))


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
        return sine.py_func(self.amplitude, self.frequency, _times(t))[0]

    def velocity(self, t: ArrayLike) -> FloatArray:
        return sine.py_func(self.amplitude, self.frequency, _times(t))[1]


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

    def _shape(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        return chirp.py_func(self.amplitude, self.f0, self.f1, self.duration, _times(t))

    def elevation(self, t: ArrayLike) -> FloatArray:
        return self._shape(t)[0]

    def velocity(self, t: ArrayLike) -> FloatArray:
        return self._shape(t)[1]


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


# ------------------------------------------------------------------ the formulas
# Each shape is one function of arithmetic and numpy ufuncs, without branches, so that the
# kernels compile it for scalars and the classes above run the same code (``.py_func``) on
# arrays. A condition enters as a 0/1 factor: 1 * v and 0 * v + w are exact.
@jit
def sine(amplitude, frequency, t):
    """Elevation [m] and velocity [m/s] of amplitude * sin(2 pi f t) at time t [s]."""
    omega = 2 * math.pi * frequency
    return amplitude * np.sin(omega * t), amplitude * omega * np.cos(omega * t)


@jit
def bump(height, length, start, x):
    """Elevation [m] and slope of a (1 - cos) bump at distance x [m]: zero before ``start``
    and after ``start + length``."""
    inside = (x >= start) & (x <= start + length)
    phase = 2 * math.pi * (x - start) / length
    z = inside * (0.5 * height * (1 - np.cos(phase)))
    return z, inside * (math.pi * height / length * np.sin(phase))


@jit
def chirp(amplitude, f0, f1, duration, t):
    """Elevation [m] and velocity [m/s] of the linear chirp from f0 to f1 [Hz] over
    ``duration`` [s], then at f1, at time t [s]."""
    rate = (f1 - f0) / duration
    tc = np.minimum(t, duration)
    phase = 2 * math.pi * (f0 * tc + 0.5 * rate * tc**2 + f1 * (t - tc))
    after = t >= duration
    frequency = after * f1 + (1 - after) * (f0 + rate * tc)
    return amplitude * np.sin(phase), amplitude * 2 * math.pi * frequency * np.cos(phase)


# ------------------------------------------------------------------ kernel forms
# Each writes its road's parameters into the road block of the parameter vector (pack, at the
# offsets of its record from P.road) and evaluates its formula from them (at).
SINE, _ = offsets("SineRoad", ("amplitude", 1), ("frequency", 1))
BUMP, _ = offsets("BumpRoad", ("height", 1), ("length", 1), ("start", 1), ("speed", 1))
CHIRP, _ = offsets("ChirpRoad", ("amplitude", 1), ("f0", 1), ("f1", 1), ("duration", 1))


def pack_sine(p: np.ndarray, road: SineRoad) -> None:
    p[P.road + SINE.amplitude], p[P.road + SINE.frequency] = road.amplitude, road.frequency


@jit
def sine_at(p, t):
    return sine(p[P.road + SINE.amplitude], p[P.road + SINE.frequency], t)


def pack_bump(p: np.ndarray, road: BumpRoad) -> None:
    q = P.road
    p[q + BUMP.height], p[q + BUMP.length] = road.height, road.length
    p[q + BUMP.start], p[q + BUMP.speed] = road.start, road.speed


@jit
def bump_at(p, t):
    q = P.road
    speed = p[q + BUMP.speed]
    z, slope = bump(p[q + BUMP.height], p[q + BUMP.length], p[q + BUMP.start], speed * t)
    return z, speed * slope


def pack_chirp(p: np.ndarray, road: ChirpRoad) -> None:
    q = P.road
    p[q + CHIRP.amplitude], p[q + CHIRP.f0] = road.amplitude, road.f0
    p[q + CHIRP.f1], p[q + CHIRP.duration] = road.f1, road.duration


@jit
def chirp_at(p, t):
    q = P.road
    return chirp(p[q + CHIRP.amplitude], p[q + CHIRP.f0], p[q + CHIRP.f1], p[q + CHIRP.duration], t)
