"""Cubic Hermite interpolation of elevation and slope samples: the road between grid points.

The slope it returns is the exact derivative of the elevation it returns, so a road's velocity
integrates to its elevation. :func:`hermite` runs compiled inside the kernels and, through
``.py_func``, on arrays.
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.roads.base import FloatArray


def interpolate_periodic(
    index: FloatArray, z: FloatArray, slope: FloatArray, dx: float
) -> tuple[FloatArray, FloatArray]:
    """Cubic Hermite interpolation of periodic elevation and slope samples spaced ``dx``.

    Returns elevation and slope at fractional sample ``index``; the slope returned is the
    exact derivative of the elevation returned, so a road's velocity integrates to its
    elevation. ``z`` and ``slope`` are (M,), or (N, M) with ``index`` (N, K) row by row.
    """
    if z.ndim == 2:
        return _hermite_rows(np.asarray(index, dtype=float), z, slope, float(dx))
    k = np.floor(index).astype(np.int64)
    t = index - k
    size = z.shape[-1]
    k %= size
    k1 = (k + 1) % size
    return hermite.py_func(t, z[k], z[k1], slope[k], slope[k1], dx)


@jit
def hermite(t, z0, z1, s0, s1, dx):
    """Cubic Hermite elevation and its derivative on one interval, t in [0, 1) (compiled for
    scalars, ``hermite.py_func`` for arrays)."""
    t2, t3 = t * t, t * t * t
    elevation = (
        (2 * t3 - 3 * t2 + 1) * z0
        + (t3 - 2 * t2 + t) * dx * s0
        + (3 * t2 - 2 * t3) * z1
        + (t3 - t2) * dx * s1
    )
    gradient = (6 * t2 - 6 * t) * (z0 - z1) / dx + (3 * t2 - 4 * t + 1) * s0 + (3 * t2 - 2 * t) * s1
    return elevation, gradient


@jit(inline="never", cache=True)  # cached: it compiles code of this file only
def _hermite_rows(index, z, slope, dx):
    """Row-wise :func:`interpolate_periodic` for (N, M) samples and (N, K) indices."""
    elevation = np.empty(index.shape)
    gradient = np.empty(index.shape)
    size = z.shape[1]
    for n in range(index.shape[0]):
        for j in range(index.shape[1]):
            u = index[n, j]
            base = np.floor(u)
            k = int(base) % size
            k1 = (k + 1) % size
            e, g = hermite(
                u - base,
                np.float64(z[n, k]),
                np.float64(z[n, k1]),
                np.float64(slope[n, k]),
                np.float64(slope[n, k1]),
                dx,
            )
            elevation[n, j] = e
            gradient[n, j] = g
    return elevation, gradient
