"""The benchmark's statistics: Student-t intervals, paired changes and frontier gains."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import stats


def interval(x: np.ndarray) -> tuple[float, float]:
    """Mean and the half-width of its 95 % Student-t interval (NaN for one sample, 0 for no
    spread)."""
    x = np.asarray(x, dtype=float)
    mean = float(x.mean())
    if x.size < 2:
        return mean, math.nan
    return mean, float(_t975(x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))


@functools.cache
def _t975(dof: int) -> float:
    return float(stats.t.ppf(0.975, dof))


def paired_change(x: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """Mean of the seed-by-seed difference x - reference and its 95 % half-width."""
    return interval(np.asarray(x, dtype=float) - np.asarray(reference, dtype=float))


def frontier_gains(
    passive: Sequence[tuple[float, float, float]], point: tuple[float, float, float]
) -> dict[str, Any]:
    """Frontier gains of a policy with means ``point`` = (C, D, T) against the passive
    points (C, D, T) (see :mod:`mr_suspension_env.benchmark.protocol` for the definitions)."""
    c, d, t = (np.asarray(v, dtype=float) for v in zip(*passive, strict=True))
    by_c, by_d = np.argsort(c), np.argsort(d)
    pc, pd, pt = point
    outside = []
    if not c.min() <= pc <= c.max():
        outside.append("comfort")
    if not d.min() <= pd <= d.max():
        outside.append("deflection")
    return {
        "deflection_gain": 1.0 - pd / float(np.interp(pc, c[by_c], d[by_c])),
        "tyre_load_gain": 1.0 - pt / float(np.interp(pc, c[by_c], t[by_c])),
        "comfort_gain": 1.0 - pc / float(np.interp(pd, d[by_d], c[by_d])),
        "outside": outside,
    }
