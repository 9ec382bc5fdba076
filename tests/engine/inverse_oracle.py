"""The inverse damper model as it was written in numpy before it was compiled (the grid, the
bracketing and the regula falsi as array operations over all points), on the same compiled
force: the tests' oracle for the compiled kernel, which must give the same currents."""

from __future__ import annotations

import numpy as np

from mr_suspension_env.dampers.base import DamperModel, FloatArray
from mr_suspension_env.engine.inverse import ITERATIONS, TOLERANCE, compiled_force


def current_for_force(
    damper: DamperModel, f: FloatArray, d: FloatArray, v: FloatArray, z: FloatArray | None = None
) -> FloatArray:
    """The currents [A] for the forces f [N] at d [m] and v [m/s] (1-d, finite), with the
    states z (n, k) or, if None, the sliding state; the grid of 17 currents."""
    forces = compiled_force(damper)

    lo, hi = damper.current_range
    currents = np.linspace(lo, hi, 17)
    table = forces(d, v, np.broadcast_to(currents, (f.size, currents.size)).copy(), z)
    gap = table - f[:, None]
    # the lowest interval whose ends bracket the desired force
    crosses = (gap[:, :-1] <= 0) != (gap[:, 1:] <= 0)
    bracketed = crosses.any(axis=1)
    first = np.argmax(crosses, axis=1)
    nearest = currents[np.argmin(np.abs(gap), axis=1)]
    far = np.flatnonzero(~bracketed)
    if far.size:  # the nearest force between grid currents: a finer grid around the best
        step = currents[1] - currents[0]
        local = np.clip(nearest[far, None] + np.linspace(-step, step, 11), lo, hi)
        zf = None if z is None else z[far]
        near = np.abs(forces(d[far], v[far], local, zf) - f[far, None])
        nearest[far] = local[np.arange(far.size), np.argmin(near, axis=1)]
    rows = np.flatnonzero(bracketed)
    out = nearest
    if rows.size:
        ends = currents[first[rows]], currents[first[rows] + 1]
        gaps = gap[rows, first[rows]], gap[rows, first[rows] + 1]
        tolerance = TOLERANCE * np.abs(f[rows]) + 1e-9 * np.ptp(table[rows], axis=1)
        zr = None if z is None else z[rows]
        out[rows] = _regula_falsi(
            forces, f[rows], d[rows], v[rows], zr, ends, gaps, tolerance, (lo, hi)
        )
    return out


def _regula_falsi(forces, f, d, v, z, ends, gaps, tolerance, bounds) -> FloatArray:
    """The currents inside the bracketing intervals ``ends`` (their force gaps ``gaps`` to the
    desired forces f) where the force is within ``tolerance`` of f: regula falsi, Illinois
    variant, each row on its own, at most :data:`ITERATIONS` steps."""
    (a, b), (ga, gb), (lo, hi) = ends, gaps, bounds
    best = np.where(np.abs(ga) < np.abs(gb), a, b)
    open_ = np.ones(f.size, dtype=bool)  # rows still iterating
    for _ in range(ITERATIONS):
        k = np.flatnonzero(open_)
        c = np.clip(a[k] - ga[k] * (b[k] - a[k]) / (gb[k] - ga[k]), lo, hi)
        zk = None if z is None else z[k]
        gc = forces(d[k], v[k], c[:, None], zk)[:, 0] - f[k]
        best[k] = c
        done = np.abs(gc) <= tolerance[k]
        open_[k[done]] = False
        if not open_.any():
            break
        keep = ~done
        k, c, gc = k[keep], c[keep], gc[keep]
        left = (gc <= 0) == (ga[k] <= 0)  # c replaces a; Illinois: halve the end that stays
        a[k], ga[k] = np.where(left, c, a[k]), np.where(left, gc, ga[k] * 0.5)
        b[k], gb[k] = np.where(left, b[k], c), np.where(left, gb[k] * 0.5, gc)
    return best
