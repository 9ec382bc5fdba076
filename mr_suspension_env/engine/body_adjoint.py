"""A half or full car's ride under a known sequence of commands of every damper, and the
gradient of its figures with respect to those commands: what the body cars' clairvoyant bound
and nonlinear MPC optimise (the quarter car's is :mod:`.adjoint`).

:func:`forward` runs the body period's own steps (:mod:`.body_period`) for one car on roads
given at the stage times of every wheel: the coil lag of each corner
(:func:`~.period.coil_current`), the classical RK4 stages staged and combined by
:func:`~.body_period.along` and :func:`~.body_period.combine`, and the car and its dampers
evaluated by :func:`~.body_period.evaluate`, the code the environment runs, so that its
figures equal the environment's to rounding. At the start of each nominal step it writes the
samples the episode metrics take (:data:`SAMPLES`), and at every RK4 stage the derivatives of
the accelerations with respect to the car's state and each coil's current (and at a step's
start those of the tyre loads), by forward differences through the same functions: each
damper's force in its own motion and current, then the body's accelerations
(:func:`~mr_suspension_env.vehicle.body.accelerations`) with the forces moved along. The four
dampers are evaluated 4 times a stage, where differencing the whole evaluation in each of the
14 states and 4 currents would evaluate them 19 times.

:func:`backward` is the discrete adjoint of those steps: from the derivatives of an objective
with respect to each sample it returns those with respect to every period's command of every
damper, through the RK4 stages, the samples and each coil's current carried from period to
period.

Dampers without internal states only, as the quarter car's. A car starts from a given state
and currents: at rest, coils off, for the bound; where the car is now, for a plan.
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import P
from mr_suspension_env.engine import body_period, rk4
from mr_suspension_env.engine.adjoint import STAGE_AT, STAGE_STEP
from mr_suspension_env.engine.body_records import BW
from mr_suspension_env.engine.period import coil_current
from mr_suspension_env.vehicle import body
from mr_suspension_env.vehicle.body import LOAD, LOAD_SIZE, MAX_CORNERS, ROAD, ROAD_SIZE, X_SIZE, Q

#: The samples a ride writes per nominal step, in order: the seat's vertical acceleration
#: [m/s^2], the body's pitch and roll accelerations [rad/s^2], each corner's deflection [m]
#: (MAX_CORNERS entries; a half car's last two 0), each corner's tyre load [N].
SAMPLES = ("seat", "pitch", "roll", "deflection", "tyre_load")
SEAT, PITCH, ROLL, DEFLECTION, TYRE = 0, 1, 2, 3, 3 + MAX_CORNERS
SAMPLE_SIZE = 3 + 2 * MAX_CORNERS
#: A stage's derivatives: rows the 7 coordinates' accelerations, then (a step's first stage
#: only) each corner's tyre load; columns the 14 states, then each coil's current.
ROWS, COLUMNS = body.COORDINATES + MAX_CORNERS, X_SIZE + MAX_CORNERS
#: Forward-difference steps of the coordinates [m, rad], their rates [m/s, rad/s], a damper's
#: displacement [m] and velocity [m/s] on its axis, and its current [A] (the quarter car's:
#: :data:`.adjoint.STEPS`).
STEP_Q, STEP_DQ, STEP_D, STEP_V, STEP_I = 1e-7, 1e-6, 1e-7, 1e-6, 1e-6
# literals: the cached backward pass compiles this file only
STATES, DQ, COORDINATES, FOUR = 14, 7, 7, 4
_AT, _STEP = (0, 1, 1, 2), (0.0, 0.5, 0.5, 1.0)
assert (STATES, DQ, COORDINATES, FOUR) == (X_SIZE, body.X.dq, body.COORDINATES, MAX_CORNERS)
assert (body.X.q, Q.heave, Q.pitch, Q.roll, _AT, _STEP) == (0, 0, 1, 2, STAGE_AT, STAGE_STEP)


@jit
def active(b, j):
    """Whether state entry j moves on this car (a half car's last two wheels do not)."""
    return j % DQ < body.BODY_DOF + int(b[body.BODY.corners])


@jit
def motion_matrix(b, motion):
    """motion[0 or 1, c, j]: the derivative of corner c's damper displacement or velocity
    (on its axis) with respect to state entry j; exact, the motion being linear in the state."""
    unit = np.zeros(X_SIZE)
    for j in range(X_SIZE):
        unit[j] = 1.0
        for c in range(int(b[body.BODY.corners])):
            motion[0, c, j], motion[1, c, j] = body.damper_motion(b, c, unit, 0)
        unit[j] = 0.0


@jit(inline="always")  # takes the damper's functions: see base.jit
def derivatives(prepare, force, p, b, work, n, xo, motion, jac, q, stage, scratch):
    """jac[n, q, stage] (:data:`ROWS` x :data:`COLUMNS`) at the car just evaluated at
    work[n, 0][xo:] (each damper prepared for its current): each damper's force differenced
    in its displacement, velocity and current, then the accelerations (and at the first stage
    the tyre loads) differenced with the forces moved to first order along."""
    w = work[n, 0]
    corners = int(b[body.BODY.corners])
    _, _, r1, _, _, _, zt = rk4.offsets(p)
    scale = p[P.damper_force_scale]
    y, forces, slopes = scratch[0], scratch[1], scratch[2:5]
    acc, loads = scratch[5], scratch[6]
    for c in range(corners):
        row, f0 = work[n, 1 + c], w[BW.force + c]
        d, v = body.damper_motion(b, c, w, xo)
        slopes[0, c] = (scale * force(p, row, d + STEP_D, v, zt, r1)[0] - f0) / STEP_D
        slopes[1, c] = (scale * force(p, row, d, v + STEP_V, zt, r1)[0] - f0) / STEP_V
        i = w[BW.current + c]
        prepare(p, row, i + STEP_I)
        slopes[2, c] = (scale * force(p, row, d, v, zt, r1)[0] - f0) / STEP_I
        prepare(p, row, i)
    for j in range(X_SIZE + corners):
        if j < X_SIZE and not active(b, j):
            for r in range(ROWS):
                jac[n, q, stage, r, j] = 0.0
            continue
        for m in range(X_SIZE):
            y[m] = w[xo + m]
        for c in range(corners):
            forces[c] = w[BW.force + c]
        if j < X_SIZE:  # a state entry, and the forces along the dampers' motion
            e = STEP_Q if j < DQ else STEP_DQ
            y[j] += e
            for c in range(corners):
                forces[c] += e * (slopes[0, c] * motion[0, c, j] + slopes[1, c] * motion[1, c, j])
        else:  # a coil's current: its damper's force
            e = STEP_I
            forces[j - X_SIZE] += e * slopes[2, j - X_SIZE]
        body.accelerations(b, y, 0, forces, 0, w, BW.road, acc, 0, loads, 0)
        for r in range(COORDINATES):
            jac[n, q, stage, r, j] = (acc[r] - w[BW.acc + r]) / e
        for c in range(MAX_CORNERS):
            tyre = LOAD_SIZE * c + LOAD.tyre
            first = stage == 0 and c < corners
            jac[n, q, stage, COORDINATES + c, j] = (
                (loads[tyre] - w[BW.loads + tyre]) / e if first else 0.0
            )
    for j in range(X_SIZE + corners, COLUMNS):
        for r in range(ROWS):
            jac[n, q, stage, r, j] = 0.0


@jit(inline="always")  # takes the damper's functions: see base.jit
def forward(prepare, force, p, b, commands, start, road_z, road_v, samples, jac, work, n):
    """Car n driven by commands[n] (periods, corners) [A] from start[n] (the 14 states of
    :data:`~mr_suspension_env.vehicle.body.X`, then each coil's current [A]) on the roads
    road_z[n], road_v[n] (each wheel's elevation [m] and velocity [m/s] at the start, middle
    and end of every nominal step, shape (steps, 3, corners)). Writes samples[n, :, q]
    (:data:`SAMPLES` at the start of step q) and jac[n, q] (:func:`derivatives`)."""
    w = work[n, 0]
    corners = int(b[body.BODY.corners])
    substeps, h = int(p[P.substeps]), p[P.h]
    _, _, r1, _, _, _, zt = rk4.offsets(p)
    motion = np.zeros((2, MAX_CORNERS, X_SIZE))
    motion_matrix(b, motion)
    scratch = np.zeros((7, max(X_SIZE, MAX_CORNERS * LOAD_SIZE)))
    for j in range(X_SIZE):
        w[BW.x0 + j] = start[n, j]
    for c in range(corners):
        w[BW.i0 + c] = start[n, X_SIZE + c]
    for k in range(commands.shape[1]):
        for c in range(corners):
            w[BW.command + c] = commands[n, k, c]
        for s in range(substeps):
            q = k * substeps + s
            for stage in range(4):  # the RK4 stages, each along the previous one's rates
                at = STAGE_AT[stage]  # the step's start, middle or end: current and road
                offset = rk4.stage_offset(p, s, 0, 1, at)
                for c in range(corners):
                    w[BW.current + c] = coil_current(p, w[BW.command + c], w[BW.i0 + c], offset)
                    w[BW.road + c * ROAD_SIZE + ROAD.elevation] = road_z[n, q, at, c]
                    w[BW.road + c * ROAD_SIZE + ROAD.velocity] = road_v[n, q, at, c]
                body_period.prepare_all(prepare, p, b, work, n)
                xo = BW.x0
                if stage > 0:
                    body_period.along(w, STAGE_STEP[stage] * h, np.int64(stage - 1))
                    xo = BW.xs
                body_period.evaluate(force, p, b, work, n, w, xo, zt, r1, np.int64(stage))
                derivatives(prepare, force, p, b, work, n, xo, motion, jac, q, stage, scratch)
                if stage == 0:
                    samples[n, SEAT, q] = body_period.seat_acceleration(b, w)
                    samples[n, PITCH, q] = w[BW.acc + Q.pitch]
                    samples[n, ROLL, q] = w[BW.acc + Q.roll]
                    for c in range(MAX_CORNERS):
                        on = c < corners
                        samples[n, DEFLECTION + c, q] = (
                            body.deflection(b, c, w, BW.x0)[0] if on else 0.0
                        )
                        samples[n, TYRE + c, q] = (
                            w[BW.loads + c * LOAD_SIZE + LOAD.tyre] if on else 0.0
                        )
            body_period.combine(w, h)
        for c in range(corners):
            w[BW.i0 + c] = coil_current(p, w[BW.command + c], w[BW.i0 + c], p[P.period])


@jit
def wheel_roads(b, grid, n, times, road_z, road_v):
    """Car n's wheels' roads at ``times`` [s] (steps, 3) on its grid, as the period reads
    them (:func:`~.body_period.wheel_road`), to road_z[n], road_v[n] (steps, 3, corners)."""
    for c in range(int(b[body.BODY.corners])):
        for q in range(times.shape[0]):
            for a in range(3):
                z, v = body_period.wheel_road(b, grid, n, c, times[q, a])
                road_z[n, q, a, c], road_v[n, q, a, c] = z, v


@jit(inline="never", cache=True)  # cached: it compiles code of this file only
def backward(jac, weights, h, lag, carried, seat, deflection, grad):
    """grad[n, k, c] = d objective / d command k of car n's coil c, from weights[n, :, q] = d
    objective / d sample q (:data:`SAMPLES`), the derivatives ``jac`` of :func:`forward`, the
    nominal step h [s], the coil lag (the current at stage position a of substep s is
    lag[s, a, 0] cmd + lag[s, a, 1] i0, the next period's i0 carried[0] cmd + carried[1] i0),
    the seat's levers ``seat`` (3) and each corner's deflection per state entry
    ``deflection`` (corners, 14)."""
    substeps, corners = lag.shape[0], grad.shape[2]
    u = np.empty((4, STATES))  # d objective / d each stage's rates
    t = np.empty(STATES)
    gx = np.empty(STATES)
    g_current = np.empty((3, corners))  # d objective / d current at a step's start, middle, end
    g_cmd, g_i0 = np.empty(corners), np.empty(corners)
    for n in range(jac.shape[0]):
        lam = np.zeros(STATES)  # d objective / d state at the end of the step
        mu = np.zeros(corners)  # d objective / d current at the start of the next period
        for k in range(grad.shape[1] - 1, -1, -1):
            for c in range(corners):
                g_cmd[c], g_i0[c] = mu[c] * carried[0], mu[c] * carried[1]
            for s in range(substeps - 1, -1, -1):
                q = k * substeps + s
                for m in range(STATES):
                    u[0, m] = h / 6 * lam[m]
                    u[1, m] = h / 3 * lam[m]
                    u[2, m] = h / 3 * lam[m]
                    u[3, m] = h / 6 * lam[m]
                    gx[m] = lam[m]
                g_current[:] = 0.0
                # the accelerations sampled are the first stage's rates of the velocities
                for j in range(3):
                    u[0, DQ + j] += weights[n, 0, q] * seat[j]
                u[0, DQ + 1] += weights[n, 1, q]
                u[0, DQ + 2] += weights[n, 2, q]
                for stage in range(3, -1, -1):
                    j = jac[n, q, stage]
                    # the transpose of the stage's Jacobian: rates (dq, acceleration)
                    for m in range(STATES):
                        total = 0.0
                        for r in range(COORDINATES):
                            total += u[stage, DQ + r] * j[r, m]
                        t[m] = total
                    for r in range(COORDINATES):
                        t[DQ + r] += u[stage, r]
                    for c in range(corners):
                        total = 0.0
                        for r in range(COORDINATES):
                            total += u[stage, DQ + r] * j[r, STATES + c]
                        g_current[_AT[stage], c] += total
                    for m in range(STATES):
                        gx[m] += t[m]
                    # the stage's state is the step's start plus a multiple of stage-1's rates
                    if stage > 0:
                        for m in range(STATES):
                            u[stage - 1, m] += _STEP[stage] * h * t[m]
                j = jac[n, q, 0]
                for c in range(corners):
                    wd, wt = weights[n, 3 + c, q], weights[n, 3 + FOUR + c, q]
                    for m in range(STATES):
                        gx[m] += wd * deflection[c, m] + wt * j[COORDINATES + c, m]
                for m in range(STATES):
                    lam[m] = gx[m]
                for a in range(3):
                    for c in range(corners):
                        g_cmd[c] += g_current[a, c] * lag[s, a, 0]
                        g_i0[c] += g_current[a, c] * lag[s, a, 1]
            for c in range(corners):
                grad[n, k, c] = g_cmd[c]
                mu[c] = g_i0[c]
