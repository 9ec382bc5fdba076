"""Roads of a car with two wheel tracks (left, right): what the half and the full car ride.

A track road gives each track's elevation and slope on a grid of spacing ``dx`` from x = 0 on
(:meth:`TrackRoad.grid`); the compiled core interpolates it by the cubic Hermite spline of
:mod:`~mr_suspension_env.roads.spline` (:func:`track_at`), so the road velocity is the exact
derivative of the elevation. Every wheel of a track runs on the same realisation: a wheel
``behind`` metres behind the front axle meets the elevation the front wheel met ``behind /
speed`` seconds before (exactly: the same grid). Before the road's start (x < 0, the rear
wheels at the start of a ride) the road is level, at 0.

* :class:`SameTracks`: one road under both tracks (identical tracks; the half car's road).
  An :class:`~mr_suspension_env.roads.ISO8608Road` is sampled at its own filter nodes, so a
  wheel on it meets exactly the elevations the quarter car meets on the same realisation.
* :class:`SidedTracks`: a road of its own under each track (a bump or a pothole on one side
  only, or two independent realisations).
* :class:`ISO8608Tracks`: two correlated ISO 8608 tracks whose coherence follows an
  isotropic road surface (the default road of the full car).

Coherence model: on an isotropic surface (Dodds and Robson, "The description of road surface
roughness", J. Sound Vib. 31(2), 1973; Robson, "The application of isotropy in road surface
modelling", J. Sound Vib. 58(4), 1978) whose single-track PSD falls as n^-2 (ISO 8608's
slope), the cross-spectrum of two tracks B apart is G(n) gamma(n) with

    gamma(n) = x K_1(x),    x = 2 pi n B,

K_1 the modified Bessel function of the second kind (the integral of the surface spectrum
~ kappa^-3 along the other wavenumber; ``tests/test_tracks.py`` checks it by
quadrature). The tracks are z_L = c + d and z_R = c - d with c, d independent, of PSDs
G (1 + gamma) / 2 and G (1 - gamma) / 2, made by harmonic superposition on a periodic grid
longer than the ride.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.roads.base import FloatArray, Road, SpatialRoad, _positive
from mr_suspension_env.roads.iso8608 import ISO8608Base, ISO8608Road, filter_nodes
from mr_suspension_env.roads.spline import hermite

#: Grid spacing [m] of tracks sampled from roads that have none of their own (4 samples per
#: 10 cm, the ISO road's spacing).
DEFAULT_DX = 0.025
#: Grid layout of :meth:`TrackRoad.grid`: (track, quantity, node); tracks LEFT, RIGHT and
#: quantities ELEVATION, SLOPE.
LEFT, RIGHT = 0, 1
ELEVATION, SLOPE = 0, 1


class TrackRoad(ABC):
    """The road under a car's two wheel tracks, at the car's constant ``speed`` [m/s], as a
    grid of spacing ``dx`` [m]."""

    name = "tracks"
    speed: float
    dx: float

    def reset(self, rng: np.random.Generator) -> None:  # noqa: B027 - deterministic roads
        """Draw a new realisation (random roads)."""

    def nodes(self, length: float) -> int:
        """The grid nodes that cover [0, length] m with the spline's right neighbour."""
        return math.ceil(length / self.dx) + 2

    @abstractmethod
    def grid(self, length: float, track_width: float, ahead: float = 0.0) -> FloatArray:
        """(2, 2, nodes(length + ahead)) array: each track's elevation [m] and slope at
        x = k dx, for a car whose tracks lie ``track_width`` [m] apart. The realisation is
        the one of a ride of ``length`` [m]; ``ahead`` [m] extends the grid past it (what a
        preview sensor reads at the ride's end) without changing it."""

    @property
    def is_random(self) -> bool:
        return type(self).reset is not TrackRoad.reset

    @property
    def iso_road(self) -> ISO8608Base | None:
        """The ISO 8608 road under a track (its class and speed are what a car's Kalman
        filter is designed for), None if there is none."""
        return None


def _sampled(road: SpatialRoad, count: int, dx: float) -> FloatArray:
    """(2, count): elevation and slope of ``road`` at x = k dx; an ISO 8608 filter road at its
    own nodes (exactly the values its kernel form interpolates between)."""
    if type(road) is ISO8608Road:
        y, z = filter_nodes(road, count)
        return np.stack([z - z[0], road.gain * (y - z)])
    return np.stack(road.profile(np.arange(count) * dx))


def _spacing(roads: list[SpatialRoad]) -> float:
    spacings = {getattr(road, "dx", DEFAULT_DX) for road in roads}
    if len(spacings) != 1:
        raise ValueError(f"the tracks' roads have different grids ({sorted(spacings)} m)")
    return spacings.pop()


def _speed(roads: list[SpatialRoad]) -> float:
    for road in roads:
        if not isinstance(road, SpatialRoad):
            raise TypeError(
                "a track takes a road given over distance (a SpatialRoad: ISO 8608, bump, "
                f"pothole, recorded profile) or None for a level track; got {road!r}"
            )
    speeds = {road.speed for road in roads}
    if len(speeds) != 1:
        raise ValueError(f"the tracks' roads have different speeds ({sorted(speeds)} m/s)")
    return speeds.pop()


class SameTracks(TrackRoad):
    """One road under both tracks: identical left and right tracks."""

    name = "same"

    def __init__(self, road: SpatialRoad) -> None:
        self.road = road
        self.speed, self.dx = _speed([road]), _spacing([road])

    def reset(self, rng: np.random.Generator) -> None:
        self.road.reset(rng)

    @property
    def is_random(self) -> bool:
        return type(self.road).reset is not Road.reset

    @property
    def iso_road(self) -> ISO8608Base | None:
        return self.road if isinstance(self.road, ISO8608Base) else None

    def grid(self, length: float, track_width: float, ahead: float = 0.0) -> FloatArray:
        track = _sampled(self.road, self.nodes(length + ahead), self.dx)
        return np.stack([track, track])


class SidedTracks(TrackRoad):
    """A road of its own under each track; None is a level track. A bump on one side:
    ``SidedTracks(BumpRoad(), None)``; a level road: ``SidedTracks(None, None, speed=20)``.
    The roads share their speed (and grid, if they have one); random roads draw independent
    realisations, left first."""

    name = "sided"

    def __init__(
        self, left: SpatialRoad | None, right: SpatialRoad | None, speed: float | None = None
    ) -> None:
        self.left, self.right = left, right
        roads = [road for road in (left, right) if road is not None]
        if roads:
            self.speed, self.dx = _speed(roads), _spacing(roads)
            if speed is not None and speed != self.speed:
                raise ValueError(f"speed {speed} differs from the roads' {self.speed} m/s")
        elif speed is None:
            raise ValueError("a level road (no road under either track) needs its speed")
        else:
            self.speed, self.dx = _positive("speed [m/s]", speed), DEFAULT_DX

    def reset(self, rng: np.random.Generator) -> None:
        for road in (self.left, self.right):
            if road is not None:
                road.reset(rng)

    @property
    def is_random(self) -> bool:
        return any(type(r).reset is not Road.reset for r in (self.left, self.right)
                   if r is not None)  # fmt: skip

    @property
    def iso_road(self) -> ISO8608Base | None:
        return next((r for r in (self.left, self.right) if isinstance(r, ISO8608Base)), None)

    def grid(self, length: float, track_width: float, ahead: float = 0.0) -> FloatArray:
        count = self.nodes(length + ahead)
        level = np.zeros((2, count))
        return np.stack([level if road is None else _sampled(road, count, self.dx)
                         for road in (self.left, self.right)])  # fmt: skip


def isotropic_coherence(n, track_width: float) -> FloatArray:
    """gamma(n) = x K_1(x), x = 2 pi n B: the coherence of two tracks ``track_width`` [m] apart
    on an isotropic surface with an n^-2 profile PSD (see the module docstring); 1 at n = 0."""
    from scipy.special import k1

    x = 2 * math.pi * np.asarray(n, dtype=float) * track_width
    with np.errstate(invalid="ignore", over="ignore"):
        return np.where(x > 0, x * k1(np.maximum(x, 1e-300)), 1.0)


class ISO8608Tracks(TrackRoad):
    """Two ISO 8608 tracks of one class, correlated as on an isotropic surface (module
    docstring); each track's PSD is the shaping filter's of :class:`ISO8608Road` (the class
    PSD between ``n_min`` and ``n_max``), on its grid. (Identical tracks of the ISO road are
    ``SameTracks(ISO8608Road(...))``: the filter's own realisation, the quarter car's.)

    Each realisation is periodic over the next power of two of grid points past the ride
    (so it does not repeat within a ride) and starts level on both tracks.
    """

    name = "iso8608_tracks"
    COHERENCES = ("isotropic",)

    def __init__(
        self,
        road_class: str = "C",
        speed: float = 20.0,
        coherence: str = "isotropic",
        n_min: float = 0.011,
        n_max: float = 10.0,
    ) -> None:
        if coherence not in self.COHERENCES:
            raise ValueError(f"unknown coherence {coherence!r}; choose one of {self.COHERENCES}")
        self.single = ISO8608Road(road_class, speed, n_min, n_max)  # the PSD, the grid
        self.road_class, self.coherence = road_class, coherence
        self.speed, self.dx = self.single.speed, self.single.dx
        self._seed: int | None = None

    def reset(self, rng: np.random.Generator) -> None:
        # the realisation is drawn when the grid's length is known, from a seed drawn now
        self._seed = int(rng.integers(0, 2**63))

    @property
    def iso_road(self) -> ISO8608Base:
        return self.single

    def psd(self, n) -> FloatArray:
        """Each track's displacement PSD [m^3] (:meth:`ISO8608Road.psd`)."""
        return self.single.psd(n)

    def grid(self, length: float, track_width: float, ahead: float = 0.0) -> FloatArray:
        if self._seed is None:
            raise RuntimeError("call reset(rng) before reading an ISO 8608 road")
        _positive("track_width [m]", track_width)
        # the period: past the ride's nodes (the grid ahead of it repeats the realisation)
        size = 1 << max(self.nodes(length) - 1, 1).bit_length()
        count = self.nodes(length + ahead)
        rng = np.random.default_rng(self._seed)
        dn = 1.0 / (size * self.dx)
        n = np.arange(size // 2 + 1) * dn
        power = 2.0 * self.psd(n) * dn  # a cosine of amplitude a has variance a^2 / 2
        power[0] = 0.0
        gamma = isotropic_coherence(n, track_width)
        common = _harmonic(np.sqrt(power * (1 + gamma) / 2), rng, n, size, self.dx)
        difference = _harmonic(np.sqrt(power * (1 - gamma) / 2), rng, n, size, self.dx)
        tracks = np.stack([common + difference, common - difference])
        tracks = tracks[:, :, np.arange(count) % size]
        tracks[:, ELEVATION] -= tracks[:, ELEVATION, :1]  # start level
        return tracks


def _harmonic(amplitude, rng, n, size: int, dx: float) -> FloatArray:
    """(2, size): elevation and slope of sum_k a_k cos(2 pi n_k x + phi_k) at x = j dx, with
    uniform random phases, by inverse FFT (the slope from the same sum)."""
    spectrum = amplitude * np.exp(1j * rng.uniform(0.0, 2 * math.pi, n.size))
    z = np.fft.irfft(spectrum, size) * size / 2.0
    slope = np.fft.irfft(2j * math.pi * n * spectrum, size) * size / 2.0
    return np.stack([z, slope])


@jit
def track_at(grid, n, track, dx, speed, behind, t):
    """Elevation [m] and velocity [m/s] under a wheel ``behind`` [m] behind the front axle on
    ``track`` of car n's grid (:meth:`TrackRoad.grid`), at time t: level before the road's
    start; NaN past its end (the ride outran its grid: an error of the caller)."""
    x = speed * t - behind
    if x < 0.0:
        return 0.0, 0.0
    u = x / dx
    k = math.floor(u)
    if k + 1 >= grid.shape[3]:
        return math.nan, math.nan
    z, slope = grid[n, track, ELEVATION], grid[n, track, SLOPE]
    e, g = hermite(u - np.float64(k), z[k], z[k + 1], slope[k], slope[k + 1], dx)
    return e, speed * g
