"""Checks of the physical properties every simulated damper model must have (the bounds below).

Shared by the ANFIS and LuGre tests. Cycles are sinusoids d = -X cos(w t) run through the
test rig; the work of a cycle is the integral of F dx = F v dt (trapezoid rule on a periodic
grid, which is spectrally accurate for smooth loops).
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.dampers import DamperModel
from mr_suspension_env.engine.rig import steady_loop

#: The force bound every damper model must keep: |F| <= 5 kN + 15 kN s/m * (|v| - 0.236 m/s)+.
FORCE_BOUND_N = 5e3
SLOPE_BOUND_N_S_M = 15e3
TRAINED_VELOCITY = 0.236


def force_bound(velocity: np.ndarray) -> np.ndarray:
    return FORCE_BOUND_N + SLOPE_BOUND_N_S_M * np.maximum(np.abs(velocity) - TRAINED_VELOCITY, 0)


def cycle_work(
    damper: DamperModel, amplitude: float, frequency: float, current: float, samples: int = 4000
) -> float:
    """Energy [J] dissipated over one steady cycle at constant current (after 3 warm-up cycles)."""
    _, v, force = steady_loop(damper, amplitude, frequency, current, samples_per_cycle=samples)
    return float(np.sum(force * v) / (samples * frequency))
