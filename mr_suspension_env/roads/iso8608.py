"""ISO 8608 random roads.

The displacement PSD of ISO 8608 is G_d(n) = G_d(n0) (n / n0)^-2 with n0 = 0.1 cycles/m and
class means G_d(n0) = 16, 64, 256, 1024, 4096, 16384, 65536, 262144 x 1e-6 m^3 for classes A
to H (the class mean, not its upper limit). Two generators draw it:

- :class:`ISO8608Road` (``"iso8608"``, the environment's default): a two-pole shaping filter
  sampled exactly on a 2.5 cm grid, generated as the car drives from a 64-bit key, so a batch
  of N cars needs constant memory per car. Its PSD is the class PSD between the corner
  frequencies ``n_min`` = 0.011 and ``n_max`` = 10 cycles/m, rolling off outside them.
- :class:`~mr_suspension_env.roads.harmonic.HarmonicISO8608Road` (``"iso8608_harmonic"``):
  harmonic superposition by inverse FFT, the class PSD exactly inside [n_min, n_max] and
  nothing outside, periodic and stored (the environment keeps one realisation per car: about
  144 kB per car for a 450 m drive).

Both interpolate elevation and slope between grid points by cubic Hermite splines, so the
road velocity is the exact derivative of the elevation, and both start level (z(0) = 0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.random import normal_pair, normal_pairs
from mr_suspension_env.base.records import DAMPER, K_NODE, K_ROAD, ROAD_SIZE, WINDOW, P, S, offsets
from mr_suspension_env.roads.base import FloatArray, SpatialRoad, _positive
from mr_suspension_env.roads.spline import hermite

#: ISO 8608 class means G_d(n0) [m^3] at n0 = 0.1 cycles/m.
ISO8608_CLASSES: dict[str, float] = {c: 16e-6 * 4**k for k, c in enumerate("ABCDEFGH")}
ISO8608_N0 = 0.1  # cycles/m


class ISO8608Base(SpatialRoad):
    """What both ISO 8608 generators share: the class, its PSD level and the frequency band."""

    def __init__(self, road_class: str, speed: float, n_min: float, n_max: float) -> None:
        super().__init__(speed)
        if road_class not in ISO8608_CLASSES:
            raise ValueError(
                f"unknown ISO 8608 road class {road_class!r}; "
                f"choose one of {sorted(ISO8608_CLASSES)}"
            )
        self.road_class = road_class
        self.n_min = _positive("n_min [cycles/m]", n_min)
        self.n_max = _positive("n_max [cycles/m]", n_max)
        if self.n_min >= self.n_max:
            raise ValueError(f"need n_min < n_max; got n_min={n_min}, n_max={n_max}")
        self.dx = 1.0 / (4.0 * self.n_max)  # grid spacing: 4 samples per wave of n_max [m]

    @property
    def g0(self) -> float:
        """Class mean G_d(n0) [m^3]."""
        return ISO8608_CLASSES[self.road_class]


class ISO8608Road(ISO8608Base):
    """Random road of an ISO 8608 class from a shaping filter, generated as the car drives.

    Elevation over distance x is the output z of the linear filter driven by white noise w:

        dy/dx = -a y + b w,    dz/dx = c (y - z),    a = 2 pi n_min,  c = 2 pi n_max,

    with b = 2 pi n0 sqrt(G_d(n0) / 2), so its one-sided displacement PSD is

        G(n) = G_d(n0) n0^2 n_max^2 / ((n^2 + n_min^2) (n^2 + n_max^2)),

    the class PSD G_d(n0) (n / n0)^-2 for n_min << n << n_max (within 1 % from 10 n_min to
    n_max / 10, -7 % at 2.83 cycles/m, the top of ISO 8608's band, with the defaults), flat below
    n_min and falling as n^-4 above n_max like a tyre's enveloping. The filter is sampled exactly
    (matrix exponential and noise covariance over one grid step ``dx``) at x_k = k dx, starting
    from its stationary distribution, and the road between samples is the cubic Hermite spline
    of the sampled elevation and slope c (y - z), so the road velocity is the exact derivative
    of its elevation. The road is shifted by z(0) to start level.

    The realisation is not periodic and not stored: it is a pure function of a 64-bit key drawn
    at :meth:`reset` (normals from the SplitMix64 sequence of the key, by Box-Muller), so the
    environment can generate it car by car, step by step, with constant memory.
    """

    name = "iso8608"

    def __init__(
        self, road_class: str = "C", speed: float = 20.0, n_min: float = 0.011, n_max: float = 10.0
    ) -> None:
        super().__init__(road_class, speed, n_min, n_max)
        self.transition, self.noise, self.stationary = shaping_filter(
            self.g0, self.n_min, self.n_max, self.dx
        )
        self.key: int | None = None
        self._y = self._z = np.zeros(0)
        #: A parameter vector holding only this road's block (what its compiled functions read).
        self.block = np.zeros(DAMPER)
        pack(self.block, self)

    def psd(self, n: ArrayLike) -> FloatArray:
        """The filter's displacement PSD G(n) [m^3] (see the class docstring)."""
        n = np.asarray(n, dtype=float)
        return (
            self.g0
            * ISO8608_N0**2
            * self.n_max**2
            / ((n**2 + self.n_min**2) * (n**2 + self.n_max**2))
        )

    @property
    def gain(self) -> float:
        """c = 2 pi n_max [1/m]: the road's slope is c (y - z)."""
        return 2 * math.pi * self.n_max

    def reset(self, rng: np.random.Generator) -> None:
        self.key = int(rng.integers(0, 2**63))
        self._y = self._z = np.zeros(0)

    def nodes(self, count: int) -> tuple[FloatArray, FloatArray]:
        """Filter states y, z at the first ``count`` grid points (z not yet shifted level)."""
        if self.key is None:
            raise RuntimeError("call reset(rng) before reading an ISO 8608 road")
        if count > self._z.size:
            self._y, self._z = filter_nodes(self, max(count, 2 * self._z.size))
        return self._y[:count], self._z[:count]

    def first_nodes(self, keys: ArrayLike) -> FloatArray:
        """Filter states (y_0, z_0, y_1, z_1) of the realisations ``keys``, shape (len(keys), 4):
        what :func:`filter_nodes` starts with, for many keys at once."""
        n1, n2 = normal_pairs(np.asarray(keys, dtype=np.uint64)[:, None], np.arange(2))
        s = self.stationary
        y0, z0 = first_node.py_func(s[0, 0], s[1, 0], s[1, 1], n1[:, 0], n2[:, 0])
        y1, z1 = filter_step.py_func(self.block, y0, z0, n1[:, 1], n2[:, 1])
        return np.stack([y0, z0, y1, z1], axis=1)

    def profile(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        index = np.asarray(x, dtype=float) / self.dx
        if np.any(index < 0):
            raise ValueError("the road starts at x = 0 (t = 0); got a negative distance")
        k = np.floor(index).astype(np.int64)
        y, z = self.nodes(int(k.max(initial=0)) + 2)
        slope = self.gain * (y - z)
        return hermite.py_func(
            index - k, z[k] - z[0], z[k + 1] - z[0], slope[k], slope[k + 1], self.dx
        )


def shaping_filter(
    g0: float, n_min: float, n_max: float, dx: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact sampling of :class:`ISO8608Road`'s filter over ``dx`` [m], state (y, z).

    Returns the transition matrix e^(A dx), the Cholesky factor of the noise covariance one
    step adds, Q = int_0^dx e^(A s) B B^T e^(A^T s) ds, and the Cholesky factor of the
    stationary covariance (Q for dx -> infinity), all in closed form: A = [[-a, 0], [c, -c]]
    is lower triangular with e^(A s) = [[e_a, 0], [c (e_a - e_c) / (c - a), e_c]],
    e_k = e^(-k s). (Closed form rather than scipy's expm: its BLAS threads, left spinning,
    slowed the compiled core's parallel threads on 2 cores.)
    """
    a, c = 2 * math.pi * n_min, 2 * math.pi * n_max
    b = 2 * math.pi * ISO8608_N0 * math.sqrt(g0 / 2)
    k = c / (c - a)

    def integral(rate: float, length: float) -> float:  # int_0^length e^(-rate s) ds
        return -math.expm1(-rate * length) / rate if math.isfinite(length) else 1.0 / rate

    def covariance(length: float) -> FloatArray:
        i_aa, i_ac, i_cc = integral(2 * a, length), integral(a + c, length), integral(2 * c, length)
        yy = b * b * i_aa
        yz = b * b * k * (i_aa - i_ac)
        zz = b * b * k * k * (i_aa - 2 * i_ac + i_cc)
        return np.array([[yy, yz], [yz, zz]])

    e_a, e_c = math.exp(-a * dx), math.exp(-c * dx)
    transition = np.array([[e_a, 0.0], [k * (e_a - e_c), e_c]])
    return transition, _cholesky2(covariance(dx)), _cholesky2(covariance(math.inf))


def _cholesky2(m: FloatArray) -> FloatArray:
    """Lower Cholesky factor of a symmetric positive definite 2 x 2 matrix."""
    l00 = math.sqrt(m[0, 0])
    l10 = m[1, 0] / l00
    return np.array([[l00, 0.0], [l10, math.sqrt(m[1, 1] - l10 * l10)]])


def filter_nodes(
    road: ISO8608Road, count: int, key: int | None = None
) -> tuple[FloatArray, FloatArray]:
    """The filter states y, z at grid points 0..count-1 of ``road``'s realisation ``key``
    (default: its present one).

    Node 0 is drawn from the stationary distribution with pair 0 (:func:`first_node`); node
    k + 1 is :func:`filter_step` of node k with pair k + 1, the step the compiled core takes.
    """
    key = road.key if key is None else key
    if key is None:
        raise RuntimeError("call reset(rng) before reading an ISO 8608 road")
    y, z = np.empty(count), np.empty(count)
    _filter_nodes(road.block, np.uint64(key), road.stationary, y, z)
    return y, z


@jit(inline="never")  # not cached: it compiles the records of another file
def _filter_nodes(p, key, stationary, y, z):
    n1, n2 = normal_pair(key, np.uint64(0))
    y[0], z[0] = first_node(stationary[0, 0], stationary[1, 0], stationary[1, 1], n1, n2)
    for k in range(1, y.size):
        w1, w2 = normal_pair(key, np.uint64(k))
        y[k], z[k] = filter_step(p, y[k - 1], z[k - 1], w1, w2)


# ------------------------------------------------------------------ the kernel form
#: The filter road's parameters in the road block of the parameter vector (from ``P.road``):
#: the speed [m/s], the grid step dx [m], the slope gain c = 2 pi n_max [1/m], the transition
#: matrix and the Cholesky factor of the noise covariance of one grid step, row by row.
BLOCK, BLOCK_SIZE = offsets(
    "FilterRoad",
    ("speed", 1),
    ("dx", 1),
    ("gain", 1),
    ("phi_yy", 1),
    ("phi_yz", 1),
    ("phi_zy", 1),
    ("phi_zz", 1),
    ("noise_yy", 1),
    ("noise_yz", 1),
    ("noise_zy", 1),
    ("noise_zz", 1),
)
assert BLOCK_SIZE <= ROAD_SIZE


def pack(p: np.ndarray, road: ISO8608Road) -> None:
    """Write the filter road's parameters into the road block of the vector ``p``."""
    q = P.road
    p[q + BLOCK.speed], p[q + BLOCK.dx], p[q + BLOCK.gain] = road.speed, road.dx, road.gain
    p[q + BLOCK.phi_yy : q + BLOCK.phi_zz + 1] = road.transition.ravel()
    p[q + BLOCK.noise_yy : q + BLOCK.noise_zz + 1] = road.noise.ravel()


@jit
def first_node(s_yy, s_zy, s_zz, w1, w2):
    """The filter state (y, z) of grid node 0, drawn from the stationary distribution (its
    Cholesky factor s) with the normal pair (w1, w2)."""
    return s_yy * w1, s_zy * w1 + s_zz * w2


@jit
def filter_step(p, y, z, w1, w2):
    """The filter state at the next grid node from (y, z) at this one and the normal pair
    (w1, w2): the exactly sampled shaping filter of :class:`ISO8608Road`."""
    q = P.road
    y_next = p[q + BLOCK.phi_yy] * y + p[q + BLOCK.noise_yy] * w1
    z_next = (
        p[q + BLOCK.phi_zy] * y + p[q + BLOCK.phi_zz] * z + p[q + BLOCK.noise_zy] * w1
        + p[q + BLOCK.noise_zz] * w2
    )  # fmt: skip
    return y_next, z_next


@jit
def filter_road_at(p, state, keys, n, t):
    """Elevation [m] and velocity [m/s] of car n's filter road at time t (non-decreasing per
    car), moving its window of two filter nodes (:data:`~mr_suspension_env.base.records.WINDOW`
    at ``S.road``) forward as needed; ``keys[n]`` holds the road's key and the index of the
    window's first node."""
    q, w = P.road, S.road
    speed, dx, gain = p[q + BLOCK.speed], p[q + BLOCK.dx], p[q + BLOCK.gain]
    u = speed * t / dx
    k = np.uint64(math.floor(u))
    while keys[n, K_NODE] < k:
        w1, w2 = normal_pair(keys[n, K_ROAD], keys[n, K_NODE] + np.uint64(2))
        y, z = state[n, w + WINDOW.y1], state[n, w + WINDOW.z1]
        state[n, w + WINDOW.y0], state[n, w + WINDOW.z0] = y, z
        state[n, w + WINDOW.y1], state[n, w + WINDOW.z1] = filter_step(p, y, z, w1, w2)
        keys[n, K_NODE] += np.uint64(1)
    y0, z0 = state[n, w + WINDOW.y0], state[n, w + WINDOW.z0]
    y1, z1 = state[n, w + WINDOW.y1], state[n, w + WINDOW.z1]
    level = state[n, w + WINDOW.level]
    e, g = hermite(
        u - np.float64(k), z0 - level, z1 - level, gain * (y0 - z0), gain * (y1 - z1), dx
    )
    return e, speed * g
