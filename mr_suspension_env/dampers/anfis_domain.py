"""The ANFIS damper's trained domain and the formulas of its domain strategy.

:class:`TrainedDomain` is the ring of the (displacement, velocity) plane the network was
trained on; the functions below are the domain strategy of
:class:`mr_suspension_env.dampers.anfis.AnfisDamper` (its module docstring says what it does
and why). Each is written once: a scalar function of arithmetic and numpy ufuncs, compiled
into the kernel form (:mod:`mr_suspension_env.dampers.anfis_form`) and run on numpy arrays by
the damper's numpy interface through ``.py_func``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.dampers.base import FloatArray


@jit
def elliptic_radii(d, v, inv_amplitude, inv_velocity_inner, inv_velocity_outer):
    """Elliptic radii (rho_in, rho_out) of (d [m], v [m/s]) for the training ellipses of
    semi-axes X [m] and V_in, V_out [m/s], given as 1/X, 1/V_in and 1/V_out. The training
    ring is rho_in >= 1 >= rho_out."""
    sd = d * inv_amplitude
    s_in = v * inv_velocity_inner
    s_out = v * inv_velocity_outer
    return np.sqrt(sd * sd + s_in * s_in), np.sqrt(sd * sd + s_out * s_out)


@jit
def ring_excess(rho_in, rho_out):
    """Distance from the training ring in elliptic radius (0 on it): rho_out - 1 outside the
    fastest training ellipse, 1 - rho_in inside the slowest one (1 at rest)."""
    return np.maximum(rho_out - 1.0, 0.0) + np.maximum(1.0 - rho_in, 0.0)


@jit
def beyond_ring(rho_out):
    """True outside the fastest training ellipse, where the raw network blows up."""
    return rho_out > 1.0


@jit
def projection_scale(rho_in, rho_out):
    """The divisor of (d, v) that projects it radially onto the ring: rho_out outside it,
    rho_in inside it, 1 on it and at rest (where the force is scaled to zero instead).
    Scalars only: the compiled force branches on it."""
    scale = rho_out if rho_out > 1.0 else 1.0
    if rho_in < 1.0 and rho_in > 0.0:
        scale = rho_in
    return scale


@jit
def post_yield_force(v, velocity_outer, damping):
    """The viscous force [N] beyond the trained velocities: damping [N s/m] times the part of
    v [m/s] beyond +-velocity_outer [m/s]."""
    return damping * (v - np.minimum(np.maximum(v, -velocity_outer), velocity_outer))


@dataclass(frozen=True)
class TrainedDomain:
    """The (displacement, velocity) ring the network was trained on: sinusoids of one amplitude.

    Training sinusoids of amplitude X and frequencies f_lo..f_hi lie between the ellipses
    (d/X)^2 + (v/V)^2 = 1 with V = 2 pi f_lo X (inner) and V = 2 pi f_hi X (outer).
    """

    amplitude: float = 0.025  # X [m]
    velocity_inner: float = 2 * math.pi * 0.5 * 0.025  # V_in [m/s], slowest training sinusoid
    velocity_outer: float = 2 * math.pi * 1.5 * 0.025  # V_out [m/s], fastest training sinusoid

    def __post_init__(self) -> None:
        if not 0 < self.velocity_inner < self.velocity_outer or self.amplitude <= 0:
            raise ValueError(
                f"need amplitude > 0 and 0 < velocity_inner < velocity_outer; got {self}"
            )

    @classmethod
    def from_sinusoids(cls, amplitude_mm: float, frequency_hz: Sequence[float]) -> TrainedDomain:
        x = amplitude_mm / 1e3
        lo, hi = frequency_hz
        return cls(x, 2 * math.pi * lo * x, 2 * math.pi * hi * x)

    def inverse_axes(self) -> tuple[float, float, float]:
        """1/X [1/m], 1/V_in and 1/V_out [s/m]: the semi-axes as :func:`elliptic_radii` (and
        the kernel form's parameters) take them."""
        return 1.0 / self.amplitude, 1.0 / self.velocity_inner, 1.0 / self.velocity_outer

    def radii(self, d: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Elliptic radii (rho_in, rho_out) of (d [m], v [m/s]); ring: rho_in >= 1 >= rho_out."""
        return elliptic_radii.py_func(d, v, *self.inverse_axes())
