"""The paper's test-machine motion and its figure of merit.

The paper characterised its damper on a hydraulic fatigue machine with sinusoids of +-25 mm
at 0.5-1.5 Hz (u = A cos 2 pi f t): :func:`sinusoid` makes such a motion and
:func:`relative_error` is the paper's eq. (8). :func:`mr_suspension_env.engine.rig.drive` runs
a damper along a motion.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.dampers.base import FloatArray, as_finite, broadcast_inputs


def sinusoid(
    amplitude: float, frequency: float, cycles: float = 1.0, samples_per_cycle: int = 1000
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Time [s], displacement [m] and velocity [m/s] of u = A cos(2 pi f t) (end excluded)."""
    if amplitude <= 0 or frequency <= 0 or cycles <= 0 or samples_per_cycle < 4:
        raise ValueError(
            "need amplitude > 0 m, frequency > 0 Hz, cycles > 0 and samples_per_cycle >= 4; got "
            f"{amplitude}, {frequency}, {cycles}, {samples_per_cycle}"
        )
    n = round(cycles * samples_per_cycle)
    t = np.arange(n) / (samples_per_cycle * frequency)
    omega = 2 * math.pi * frequency
    return t, amplitude * np.cos(omega * t), -amplitude * omega * np.sin(omega * t)


def relative_error(measured: ArrayLike, model: ArrayLike) -> float:
    """The paper's eq. (8): sum |F_exp - F_mod| / sum |F_exp| over the samples given."""
    f_exp = as_finite("measured", measured)
    f_mod = as_finite("model", model)
    f_exp, f_mod = broadcast_inputs(measured=f_exp, model=f_mod)
    total = np.sum(np.abs(f_exp))
    if total == 0:
        raise ValueError("relative error is undefined for an all-zero measured force")
    return float(np.sum(np.abs(f_exp - f_mod)) / total)
