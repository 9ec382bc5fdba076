"""The ANFIS damper's domain strategy restated in numpy, as an oracle for its compiled form.

The damper's force has one definition in the library, the compiled kernel form
(:mod:`mr_suspension_env.dampers.anfis_form`), which its numpy interface runs too. This is an
independent statement of the module docstring of :mod:`mr_suspension_env.dampers.anfis`:
elliptic radii by ``np.hypot``, the raw network by :class:`AnfisNetwork` (normalised rule
weights over the full rule grid, not the compiled form's factorised contraction), the
projections and the viscous term by ``np.where`` and ``np.clip``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.dampers import AnfisDamper


def radii(damper: AnfisDamper, d: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rho_in, rho_out) of (d [m], v [m/s]): sqrt((d/X)^2 + (v/V)^2) for V_in and V_out."""
    dom = damper.domain
    s = d / dom.amplitude
    return np.hypot(s, v / dom.velocity_inner), np.hypot(s, v / dom.velocity_outer)


def force(damper: AnfisDamper, d: ArrayLike, v: ArrayLike, i: ArrayLike) -> np.ndarray:
    """Force [N] at d [m], v [m/s], i [A]: the network on the ring, at the radial projection
    onto the outer ellipse outside it (plus the post-yield viscous term), rho_in times the
    network at the projection onto the inner ellipse inside it."""
    d, v, i = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (d, v, i)))
    rho_in, rho_out = radii(damper, d, v)
    inner = rho_in < 1.0
    scale = np.where(rho_out > 1.0, rho_out, 1.0)
    scale = np.where(inner & (rho_in > 0.0), rho_in, scale)
    network = 1e3 * damper.network(1e3 * d / scale, 1e3 * v / scale, i)  # kN -> N
    network = np.where(inner, rho_in * network, network)
    v_max = damper.domain.velocity_outer
    return network + damper.post_yield_damping * (v - np.clip(v, -v_max, v_max))


def excess(damper: AnfisDamper, d: ArrayLike, v: ArrayLike) -> np.ndarray:
    """rho_out - 1 outside the outer ellipse, 1 - rho_in inside the inner one, else 0."""
    d, v = np.broadcast_arrays(np.asarray(d, dtype=float), np.asarray(v, dtype=float))
    rho_in, rho_out = radii(damper, d, v)
    return np.where(rho_out > 1.0, rho_out - 1.0, 0.0) + np.where(rho_in < 1.0, 1.0 - rho_in, 0.0)
