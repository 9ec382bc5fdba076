"""A linear viscous damper whose damping coefficient varies linearly with the coil current.

A reference model for tests and for the linear analysis of the suspension: F = c(I) v with
c(I) = c_min + (c_max - c_min) I / I_max. The defaults are the energy-equivalent damping of the
paper's ANFIS damper on its 1.00 Hz, 25 mm test loop, c = W / (pi omega X^2): W = 102.8 J at
0 A gives 8.33 kN s/m and W = 314.6 J at 0.8 A gives 25.5 kN s/m (the ANFIS test checks these).
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import DAMPER, offsets
from mr_suspension_env.dampers.base import DamperModel, FloatArray, as_finite, pack_record

#: The damper's block of the core's parameter vector (from DAMPER).
LINEAR, LINEAR_SIZE = offsets(
    "LinearParams",
    ("c_min", 1),  # N s/m at 0 A
    ("c_max", 1),  # N s/m at current_max
    ("current_max", 1),  # A, the top of the current range
)
#: The kernel form's scratch: the damping coefficient at the present current [N s/m].
SCRATCH, SCRATCH_SIZE = offsets("LinearScratch", ("damping", 1))


# One definition of each formula: compiled into the kernels, and run on numpy arrays by the
# numpy interface through ``.py_func``.
@jit
def damping(c_min, c_max, current_max, i):
    """c(I) [N s/m] at the current i [A]: linear from c_min at 0 A to c_max at current_max."""
    return c_min + (c_max - c_min) * i / current_max


@jit
def viscous_force(c, v):
    """F = c v [N] from the damping c [N s/m] and the velocity v [m/s]."""
    return c * v


class LinearDamper(DamperModel):
    """F = c(I) v, with c(I) linear in current from ``c_min`` at 0 A to ``c_max`` at 0.8 A.

    Args:
        c_min: damping coefficient at 0 A [N s/m].
        c_max: damping coefficient at the top of :attr:`current_range` [N s/m]; ``None``
            means the same as ``c_min`` (a passive damper that ignores the current).
    """

    name = "linear"

    def __init__(self, c_min: float = 8330.0, c_max: float | None = 25500.0) -> None:
        c_min = float(as_finite("c_min", c_min))
        c_max = c_min if c_max is None else float(as_finite("c_max", c_max))
        if c_min < 0 or c_max < 0:
            raise ValueError(f"damping coefficients must be >= 0 N s/m; got {c_min}, {c_max}")
        self.c_min = c_min
        self.c_max = c_max

    def _force(self, d: FloatArray, v: FloatArray, i: FloatArray, z: FloatArray) -> FloatArray:
        c = damping.py_func(self.c_min, self.c_max, self.current_range[1], i)
        return viscous_force.py_func(c, v)

    def __repr__(self) -> str:
        return f"LinearDamper(c_min={self.c_min}, c_max={self.c_max})"


# ------------------------------------------------------------------ the kernel form
# (the interface described in mr_suspension_env.dampers.forms)
def pack(damper: LinearDamper) -> tuple[np.ndarray, int]:
    params = pack_record(
        LINEAR,
        LINEAR_SIZE,
        c_min=damper.c_min,
        c_max=damper.c_max,
        current_max=damper.current_range[1],
    )
    return params, SCRATCH_SIZE


@jit
def prepare(p, sc, i):
    """c(I) [N s/m] at the current i [A] into the scratch."""
    sc[SCRATCH.damping] = damping(
        p[DAMPER + LINEAR.c_min], p[DAMPER + LINEAR.c_max], p[DAMPER + LINEAR.current_max], i
    )


@jit
def force(p, sc, d, v, z, rate):
    """F = c(I) v [N] at v [m/s]; no states, no fitted domain."""
    return viscous_force(sc[SCRATCH.damping], v), False, 0.0


@jit
def stiffness(p, sc, d, v):
    return 0.0


@jit
def sliding(p, sc, v, z):
    """No internal states."""
