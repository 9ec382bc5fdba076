"""A ride driven by a known sequence of commands, and the gradient of its figures with respect
to those commands: what the clairvoyant bound optimises (:mod:`mr_suspension_env.benchmark.
bound`).

:func:`forward` runs the period's own steps for one car on a road given at the stage times:
the coil lag of :func:`~mr_suspension_env.engine.period.coil_current`, the classical RK4 steps
of :mod:`~mr_suspension_env.engine.rk4` and the car and damper of
:func:`~mr_suspension_env.engine.period.evaluate` (the same code the environment runs, so its
figures equal the environment's to rounding). It writes the samples the episode metrics take
at the start of each nominal step (body acceleration, deflection, tyre load) and, at every RK4
stage, the derivatives of the accelerations with respect to the car's state and the coil
current, by forward differences of that same evaluation (:data:`STEPS`).

:func:`backward` is the discrete adjoint of those steps: from the derivatives of an objective
with respect to each sample it returns the derivatives with respect to each period's command,
through the RK4 stages, the samples and the coil current carried from period to period.

Dampers without internal states only (the period's refinement of stiff damper states is not
followed). A car starts from a given state and coil current: at rest, coil off, as after a
reset, for the clairvoyant bound; where the car is now, for a receding-horizon plan
(:mod:`mr_suspension_env.controllers.nmpc`).
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import P
from mr_suspension_env.engine import rk4
from mr_suspension_env.engine.period import coil_current, evaluate

#: Forward-difference steps of the state (z_s [m], v_s [m/s], z_u [m], v_u [m/s]) and of the
#: current [A]: small against the scales the force changes over (about 1 mm/s near rest at
#: 0.8 A), large against rounding.
STEPS = (1e-7, 1e-6, 1e-7, 1e-6, 1e-6)
#: Per stage: d a_s / d state (4), d a_u / d state (4), d a_s / d i, d a_u / d i; then at the
#: first stage of a step only, d tyre load / d state (4).
JACOBIAN = 14
#: The classical RK4 stages: the fraction of the step h that each one's state lies along the
#: previous stage's rates, and where in the step it is (rk4.START, MIDDLE, END: its current
#: and its road).
STAGE_STEP = (0.0, 0.5, 0.5, 1.0)
STAGE_AT = (0, 1, 1, 2)  # literal: the cached backward pass compiles this file only
assert STAGE_AT == (rk4.START, rk4.MIDDLE, rk4.MIDDLE, rk4.END)


@jit(inline="always")  # takes the damper's functions: see base.jit
def _stage(prepare, force, p, row, x0, x1, x2, x3, i, road_z, road_v, jac, n, q, c):
    """(a_s, a_u, tyre load) at one RK4 stage c of step q, current i, and their derivatives
    into jac[n, q, c]: the evaluation at the stage, then with each state entry and the current
    moved by its step (one evaluation in a loop, so that it compiles once)."""
    _, z, r1, _, _, _, _ = rk4.offsets(p)
    prepare(p, row, i)
    a_s = a_u = load = 0.0
    for k in range(6):  # the stage itself, the four state entries moved, the current moved
        e = STEPS[k - 1] if k > 0 else 0.0
        if k == 5:
            prepare(p, row, i + e)
        moved = evaluate(force, p, row, x0 + (e if k == 1 else 0.0), x1 + (e if k == 2 else 0.0),
                         x2 + (e if k == 3 else 0.0), x3 + (e if k == 4 else 0.0), z, r1, road_z,
                         road_v)  # fmt: skip
        if k == 0:
            a_s, a_u, load = moved[0], moved[1], moved[4]
        elif k < 5:
            jac[n, q, c, k - 1] = (moved[0] - a_s) / e
            jac[n, q, c, 3 + k] = (moved[1] - a_u) / e
            if c == 0:
                jac[n, q, c, 9 + k] = (moved[4] - load) / e
        else:
            jac[n, q, c, 8] = (moved[0] - a_s) / e
            jac[n, q, c, 9] = (moved[1] - a_u) / e
    return a_s, a_u, load


@jit
def _along(x0, x1, x2, x3, c, ds, a_s, du, a_u):
    """An RK4 stage's car state: the step's start moved by c [s] along the previous stage's
    rates (the body and wheel velocities ds, du and accelerations a_s, a_u)."""
    return x0 + c * ds, x1 + c * a_s, x2 + c * du, x3 + c * a_u


@jit(inline="always")  # takes the damper's functions: see base.jit
def forward(prepare, force, p, commands, start, road_z, road_v, samples, jac, work, n):
    """Car n driven by commands[n] [A], one per period, from start[n] (z_s [m], v_s [m/s], z_u
    [m], v_u [m/s], the coil current [A]) on the road road_z[n], road_v[n] (elevation [m],
    velocity [m/s] at the start, middle and end of every nominal step, shape (steps, 3)).
    Writes samples[n, 0:3, q] (a_s, deflection, tyre load at the start of step q) and jac[n, q]
    (:data:`JACOBIAN`)."""
    row = work[n]
    substeps, h = int(p[P.substeps]), p[P.h]
    rates = np.zeros((4, 4))  # per stage: v_s, a_s, v_u, a_u
    x0, x1, x2, x3, i0 = start[n, 0], start[n, 1], start[n, 2], start[n, 3], start[n, 4]
    for k in range(commands.shape[1]):
        cmd = commands[n, k]
        for s in range(substeps):
            q = k * substeps + s
            for c in range(4):  # the RK4 stages, each along the previous one's rates
                at = STAGE_AT[c]  # the step's start, middle or end: current and road
                i = coil_current(p, cmd, i0, rk4.stage_offset(p, s, 0, 1, at))
                prev = max(c - 1, 0)
                y0, y1, y2, y3 = _along(x0, x1, x2, x3, STAGE_STEP[c] * h, rates[prev, 0],
                                        rates[prev, 1], rates[prev, 2], rates[prev, 3])  # fmt: skip
                zr, vr = road_z[n, q, at], road_v[n, q, at]
                a_s, a_u, load = _stage(prepare, force, p, row, y0, y1, y2, y3, i, zr, vr, jac,
                                        n, q, c)  # fmt: skip
                if c == 0:
                    samples[n, 0, q], samples[n, 1, q], samples[n, 2, q] = a_s, x0 - x2, load
                rates[c, 0], rates[c, 1], rates[c, 2], rates[c, 3] = y1, a_s, y3, a_u
            x0 = rk4.combine(x0, h, rates[0, 0], rates[1, 0], rates[2, 0], rates[3, 0])
            x1 = rk4.combine(x1, h, rates[0, 1], rates[1, 1], rates[2, 1], rates[3, 1])
            x2 = rk4.combine(x2, h, rates[0, 2], rates[1, 2], rates[2, 2], rates[3, 2])
            x3 = rk4.combine(x3, h, rates[0, 3], rates[1, 3], rates[2, 3], rates[3, 3])
        i0 = coil_current(p, cmd, i0, p[P.period])


@jit(inline="never", cache=True)  # cached: it compiles code of this file only
def backward(jac, weights, h, lag, carried, grad):
    """grad[n, k] = d objective / d command k of car n, from weights[n, 0:3, q] = d objective /
    d (a_s, deflection, tyre load) of sample q, the derivatives ``jac`` of :func:`forward`, the
    nominal step h [s] and the coil lag's coefficients: the current at stage c of substep s is
    lag[s, c, 0] cmd + lag[s, c, 1] i0, the next period's i0 is carried[0] cmd + carried[1] i0.
    """
    substeps = lag.shape[0]
    u = np.empty((4, 4))  # d objective / d stage rates (d z_s, d v_s, d z_u, d v_u)
    t = np.empty(4)
    gx = np.empty(4)
    g_current = np.empty(3)  # d objective / d current at a step's start, middle and end
    for n in range(jac.shape[0]):
        lam = np.zeros(4)  # d objective / d state at the end of the step
        mu = 0.0  # d objective / d current at the start of the next period
        for k in range(grad.shape[1] - 1, -1, -1):
            g_cmd, g_i0 = mu * carried[0], mu * carried[1]
            for s in range(substeps - 1, -1, -1):
                q = k * substeps + s
                for m in range(4):
                    u[0, m] = h / 6 * lam[m]
                    u[1, m] = h / 3 * lam[m]
                    u[2, m] = h / 3 * lam[m]
                    u[3, m] = h / 6 * lam[m]
                    gx[m] = lam[m]
                g_current[:] = 0.0
                u[0, 1] += weights[n, 0, q]  # the sample a_s is the first stage's rate of v_s
                for c in range(3, -1, -1):  # stages 4, 3, 2, 1
                    j = jac[n, q, c]
                    # the transpose of the stage's Jacobian: rates (v_s, a_s, v_u, a_u)
                    for m in range(4):
                        t[m] = u[c, 1] * j[m] + u[c, 3] * j[4 + m]
                    t[1] += u[c, 0]
                    t[3] += u[c, 2]
                    g_current[STAGE_AT[c]] += u[c, 1] * j[8] + u[c, 3] * j[9]
                    for m in range(4):
                        gx[m] += t[m]
                    # the stage's state is the step's start plus a multiple of c-1's rates
                    if c > 0:
                        for m in range(4):
                            u[c - 1, m] += STAGE_STEP[c] * h * t[m]
                gx[0] += weights[n, 1, q]
                gx[2] -= weights[n, 1, q]
                j = jac[n, q, 0]
                for m in range(4):
                    gx[m] += weights[n, 2, q] * j[10 + m]
                    lam[m] = gx[m]
                for c in range(3):
                    g_cmd += g_current[c] * lag[s, c, 0]
                    g_i0 += g_current[c] * lag[s, c, 1]
            grad[n, k] = g_cmd
            mu = g_i0
