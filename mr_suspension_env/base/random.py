"""Counter-based normal random numbers: any pair of a stream can be drawn on its own.

The compiled core draws road and sensor noise car by car and step by step from a 64-bit key
per stream, so a batch of cars needs no generator state and a car's draws do not depend on
how many cars share its batch.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mr_suspension_env.base.jit import jit

_GAMMA = 0x9E3779B97F4A7C15  # SplitMix64's increment


@jit
def _splitmix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@jit
def normal_pair(key, j):
    """Standard normal pair number ``j`` of the stream ``key`` (SplitMix64, Box-Muller).

    Pair j uses outputs 2j + 1 and 2j + 2 of SplitMix64 seeded with ``key``; any pair can be
    drawn on its own, which is what lets the compiled core generate roads and sensor noise car
    by car. Compiled
    for scalars; :func:`normal_pairs` runs the same code on arrays.
    """
    gamma = np.uint64(_GAMMA)
    state = key + (np.uint64(2) * j + np.uint64(1)) * gamma
    u1 = ((_splitmix(state) >> np.uint64(11)) + np.uint64(1)) * 2.0**-53  # (0, 1]
    u2 = (_splitmix(state + gamma) >> np.uint64(11)) * 2.0**-53  # [0, 1)
    radius = np.sqrt(-2.0 * np.log(u1))
    return radius * np.cos(2 * math.pi * u2), radius * np.sin(2 * math.pi * u2)


def normal_pairs(key: ArrayLike, j: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`normal_pair` for arrays of keys (integers below 2^64) and pair numbers, which
    broadcast."""
    keys, pairs = np.broadcast_arrays(np.asarray(key, dtype=np.uint64), np.asarray(j, np.uint64))
    first, second = np.empty(keys.shape), np.empty(keys.shape)
    _normal_pairs(keys.flatten(), pairs.flatten(), first.reshape(-1), second.reshape(-1))
    return first, second


@jit(inline="never", cache=True)  # cached: it compiles code of this file only
def _normal_pairs(keys, pairs, first, second):
    for m in range(keys.size):
        first[m], second[m] = normal_pair(keys[m], pairs[m])
