"""The classical Runge-Kutta method as the engine runs it: the stage-time grid of a control
period, and the damper's internal states staged and advanced in the work row.

The period (:mod:`mr_suspension_env.engine.period`) and the damper test rig
(:mod:`mr_suspension_env.engine.rig`) both integrate with these functions.

A car's work row holds, from ``P.work_rk4`` on, the damper's k internal states, their rates at
the four stages and the states of the stage being evaluated, k entries each
(:func:`offsets`).
"""

from __future__ import annotations

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import P

#: Stages of an RK4 step on the period's grid: its start, its middle and its end.
START, MIDDLE, END = 0, 1, 2


@jit
def offsets(p):
    """(k, z, r1, r2, r3, r4, zt): the number of damper states and where the work row holds
    them, their rates at the four stages and a stage's states."""
    k = int(p[P.damper_states])
    z = int(p[P.work_rk4])
    return k, z, z + k, z + 2 * k, z + 3 * k, z + 4 * k, z + 5 * k


@jit
def stage_offset(p, s, r, m, stage):
    """Time [s] from the period's start of ``stage`` (:data:`START`, :data:`MIDDLE`,
    :data:`END`) of RK4 step r of nominal step s, which is split into m steps. Stage j of the
    period's grid, the times roads sampled in numpy are read at, is
    ``2 * (s * m + r) + stage``."""
    nominal = p[P.h]
    h = nominal / m
    start = s * nominal + r * h
    if stage == START:
        return start
    if stage == MIDDLE:
        return start + 0.5 * h
    if s == int(p[P.substeps]) - 1 and r == m - 1:
        return p[P.period]  # the period's last stage lies at its end to the last bit
    return start + h


@jit
def along(row, tmp, z, h, rate, k):
    """row[tmp:tmp+k] = row[z:z+k] + h row[rate:rate+k]: a Runge-Kutta stage's damper states."""
    for m in range(k):
        row[tmp + m] = row[z + m] + h * row[rate + m]


@jit
def combine(x, h, k1, k2, k3, k4):
    """The classical Runge-Kutta step of x from its four stage derivatives."""
    return x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


@jit
def advance(p, row, h):
    """Advance the damper states in ``row`` by one step h [s] from their four stage rates."""
    k, z, r1, r2, r3, r4, _ = offsets(p)
    for e in range(k):
        row[z + e] = combine(row[z + e], h, row[r1 + e], row[r2 + e], row[r3 + e], row[r4 + e])
