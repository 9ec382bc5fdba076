"""One control period of one car: the only integrator of the package.

A period holds the command (from the action, clipped to the action space) while the coil
current follows it with its first-order lag, integrated exactly; the car and the damper's
internal states advance by ``substeps`` classical Runge-Kutta steps, with the road and the
current evaluated at every stage time. At the start of each RK4 step the running episode
metrics and the reward terms take a sample; at the period's end the car is evaluated once more
for the observation and the info values.

Integrator choice: the ANFIS force is steep near zero velocity (about 130 kN s/m on the damper
axis at 0.8 A), which makes explicit Euler at 1 ms unreliable. RK4 with steps of 2 ms (5 per
default 10 ms control period) changes the RMS body acceleration, deflection and dynamic tyre
load of a 20 s class C run at 20 m/s by at most 0.03 % against a 10 times finer step, at 0,
0.4 and 0.8 A (``tests/envs/test_convergence.py``). Damper models with stiff internal states
(the LuGre z: rate a0 |v|, thousands per second on rough roads) report their stiffness; when
stiffness x step would exceed :data:`STIFF_STEP` at the start of a nominal RK4 step, that
step of that car is split into proportionally more, smaller RK4 steps (metrics and rewards
keep their nominal sample rate). Choosing at every nominal step, not once per period, follows
a state that stiffens within the period (a LuGre damper on ISO class G-H roads). A state that
becomes non-finite or leaves :data:`BOUNDS` makes the step fail with an error.

This module holds the period's named steps; the period itself, the sequence of them
(``period`` in :mod:`mr_suspension_env.engine.kernel_template`), is compiled once per damper
form beside the kernels that name the form's compiled functions (the interface of
:mod:`mr_suspension_env.dampers.forms`; the period uses ``prepare``, ``force`` and
``stiffness``); the steps that call them take them as arguments and are inlined there.
"""

from __future__ import annotations

import math

from mr_suspension_env.base.jit import called, jit
from mr_suspension_env.base.records import (
    OBS_ENTRY,
    OBS_SIZE,
    S_SIZE,
    TERM_ENTRY,
    TERM_SIZE,
    P,
    S,
)
from mr_suspension_env.engine import rk4
from mr_suspension_env.engine.observe import measure, quantities
from mr_suspension_env.metrics import add_sample
from mr_suspension_env.roads.kernel import road_at
from mr_suspension_env.vehicle import equations as car

#: Largest (state stiffness x RK4 step) allowed for damper states before the step is refined;
#: RK4 is stable up to 2.78 and accurate well below it.
STIFF_STEP = 1.0
#: What no quarter car on a road reaches, even flying off an ISO class H road at 40 m/s (whose
#: road velocity has an RMS of tens of m/s): body and wheel displacement [m], velocity [m/s]
#: and acceleration [m/s^2] (10,000 g). A state beyond them (or non-finite) is an integration
#: that failed, reported as an error rather than returned as an observation.
BOUNDS = (1e3, 1e3, 1e5)


@jit
def command(p, action):
    """(command [A], clipped) of one action in the configured action mode."""
    physical = p[P.physical] != 0.0
    lo = p[P.current_lo] if physical else -1.0
    hi = p[P.current_hi] if physical else 1.0
    # the action space's float32 bounds lie within float32 rounding (2^-24 relative) of the
    # float64 ones: an action there is the bound, not a clip
    clipped = action < lo - abs(lo) * 2.0**-24 or action > hi + abs(hi) * 2.0**-24
    a = min(max(action, lo), hi)
    if not physical:
        a = p[P.current_lo] + (a + 1.0) * 0.5 * (p[P.current_hi] - p[P.current_lo])
    return a, clipped


@jit(inline="always")  # takes the damper's functions: see base.jit
def evaluate(force, p, sc, z_s, v_s, z_u, v_u, z, rate, road_z, road_v):
    """The car's accelerations and forces at one state, with the damper's states at sc[z:]
    and their rates written to sc[rate:]: (a_s, a_u [m/s^2], damper force, bump stop [N],
    tyre load [N], outside, excess). Arrays travel with offsets, not as views: a view is a
    reference count, shared by the threads of the parallel kernel."""
    d, v = car.damper_motion(p, z_s, v_s, z_u, v_u)
    f_model, outside, excess = force(p, sc, d, v, z, rate)
    f_damper = p[P.damper_force_scale] * f_model  # the installed damper's (1: the model's)
    body, wheel, bump, load = car.accelerations(p, z_s, v_s, z_u, v_u, f_damper, road_z, road_v)
    return body, wheel, f_damper, bump, load, outside, excess


@jit(inline="always")  # takes the damper's functions: see base.jit
def refined(stiffness, p, sc, z_s, v_s, z_u, v_u):
    """RK4 steps per nominal step at this car state, the damper prepared in ``sc``: keeps
    stiffness x step <= STIFF_STEP."""
    d, v = car.damper_motion(p, z_s, v_s, z_u, v_u)
    return max(1, math.ceil(stiffness(p, sc, d, v) * p[P.h] / STIFF_STEP))


@jit(inline="always")  # takes the damper's functions: see base.jit
def refinement(prepare, stiffness, p, state, work, n):
    """RK4 steps per nominal step for car n at the start of its next period."""
    sc = work[n]
    prepare(p, sc, state[n, S.current])
    return refined(stiffness, p, sc, state[n, S.z_s], state[n, S.v_s], state[n, S.z_u],
                    state[n, S.v_u])  # fmt: skip


@jit
def stage(p, state, keys, road_in, n, j, offset, t, cmd, i0):
    """Coil current [A], road (elevation [m], velocity [m/s]) and time [s] at ``offset`` [s]
    from the period's start t; j is the stage's index on the period's grid
    (:func:`mr_suspension_env.engine.rk4.stage_offset`), which roads sampled in numpy are read
    at. The current follows the command ``cmd`` from ``i0`` (:func:`coil_current`)."""
    road_z, road_v = road_at(p, state, keys, road_in, n, j, t + offset)
    return coil_current(p, cmd, i0, offset), road_z, road_v, t + offset


@jit
def coil_current(p, cmd, i0, offset):
    """Coil current [A] ``offset`` [s] after the start of a period that began at ``i0`` [A]
    under the command ``cmd`` [A]: the coil's first-order lag, integrated exactly. Plain
    arithmetic in ``cmd`` and ``i0``, so that it also runs on arrays (``.py_func``)."""
    tau = p[P.coil_time_constant]
    if offset == 0.0:
        return i0
    if tau > 0:
        return cmd + (i0 - cmd) * math.exp(-offset / tau)
    return cmd


@jit
def entry(table, k, size):
    """Where entry k of a packed table starts: a table at ``table`` holds its number of
    entries, then the entries, ``size`` values each (records of
    :mod:`mr_suspension_env.base.records`)."""
    return table + 1 + k * size


@jit
def _sample_terms(p, row, q, sums):
    """Add this sample of every reward term to its sum at row[sums:]: (quantity / reference)^2,
    or quantity / reference for a term that is not squared."""
    terms = int(p[P.term_table])
    for k in range(int(p[terms])):
        e = entry(terms, k, TERM_SIZE)
        value = row[q + int(p[e + TERM_ENTRY.quantity])] / p[e + TERM_ENTRY.reference]
        row[sums + k] += value * value if p[e + TERM_ENTRY.squared] != 0.0 else value


@called
def sample(p, state, row, n, x0, x1, x2, x3, forces, road_z, i, cmd, clipped, ts):
    """The nominal step's sample: the quantities at its start, the running episode metrics and
    the reward terms."""
    q, sums = int(p[P.work_quantities]), int(p[P.work_terms])
    quantities(row, q, p, state, n, x0, x1, x2, x3, forces, road_z, i, cmd, clipped, ts)
    add_sample(p, P.sos, int(p[P.sos_count]), state, n, S.metrics,
               forces[0], x0 - x2, forces[4], p[P.static_load], forces[3] != 0.0,
               p[P.coil_resistance] * i * i, 1.0 if forces[5] else 0.0)  # fmt: skip
    _sample_terms(p, row, q, sums)


@jit(inline="always")  # takes the damper's functions: see base.jit
def _staged(force, p, row, x0, x1, x2, x3, ds, du, a_s, a_u, c, rate_in, rate_out, road_z,
            road_v):  # fmt: skip
    """The car at an RK4 stage c [s] along the previous stage's rates, evaluated: positions
    along its velocities (ds, du), velocities along its accelerations (a_s, a_u), the damper
    states along their rates at row[rate_in:], their new rates to row[rate_out:]. Returns the
    stage's velocities and the evaluation (:func:`evaluate`)."""
    k, z, _, _, _, _, zt = rk4.offsets(p)
    vs, vu = x1 + c * a_s, x3 + c * a_u
    rk4.along(row, zt, z, c, rate_in, k)
    forces = evaluate(force, p, row, x0 + c * ds, vs, x2 + c * du, vu, zt, rate_out, road_z,
                      road_v)  # fmt: skip
    return vs, vu, forces


@jit(inline="always")  # takes the damper's functions: see base.jit
def rk4_step(prepare, force, p, state, keys, road_in, n, row, s, r, m, t, cmd, i0,
              x0, x1, x2, x3, first):  # fmt: skip
    """One RK4 step r of nominal step s (split into m) of car n, from the state x0..x3 whose
    evaluation ``first`` (from :func:`evaluate`) wrote the damper states' first rates; returns
    the state at the step's end and the current, road and time there."""
    _, _, r1, r2, r3, r4, _ = rk4.offsets(p)
    h = p[P.h] / m
    h_half = 0.5 * h
    j = 2 * (s * m + r)
    a1, b1 = first[0], first[1]
    middle = rk4.stage_offset(p, s, r, m, rk4.MIDDLE)
    i, zh, vh, _ = stage(p, state, keys, road_in, n, j + 1, middle, t, cmd, i0)
    prepare(p, row, i)
    v2s, v2u, forces = _staged(force, p, row, x0, x1, x2, x3, x1, x3, a1, b1, h_half, r1, r2,
                               zh, vh)  # fmt: skip
    a2, b2 = forces[0], forces[1]
    v3s, v3u, forces = _staged(force, p, row, x0, x1, x2, x3, v2s, v2u, a2, b2, h_half, r2, r3,
                               zh, vh)  # fmt: skip
    a3, b3 = forces[0], forces[1]
    end = rk4.stage_offset(p, s, r, m, rk4.END)
    i, road_z, road_v, ts = stage(p, state, keys, road_in, n, j + 2, end, t, cmd, i0)
    prepare(p, row, i)
    v4s, v4u, forces = _staged(force, p, row, x0, x1, x2, x3, v3s, v3u, a3, b3, h, r3, r4,
                               road_z, road_v)  # fmt: skip
    a4, b4 = forces[0], forces[1]
    y0 = rk4.combine(x0, h, x1, v2s, v3s, v4s)
    y2 = rk4.combine(x2, h, x3, v2u, v3u, v4u)
    y1 = rk4.combine(x1, h, a1, a2, a3, a4)
    y3 = rk4.combine(x3, h, b1, b2, b3, b4)
    rk4.advance(p, row, h)
    return y0, y1, y2, y3, i, road_z, road_v, ts


@jit
def load_damper_states(p, state, row, n):
    """Copy car n's damper states from its state row into the work row."""
    k, z = int(p[P.damper_states]), int(p[P.work_rk4])
    for m in range(k):
        row[z + m] = state[n, S_SIZE + m]


@jit(inline="always")  # takes the damper's functions: see base.jit
def finish(force, p, state, keys, row, out, n, x0, x1, x2, x3, i, road_z, road_v, cmd, clipped):
    """Store car n's state at the period's end, evaluate it for the observation and the info
    values, write its output row; 1 if the state is not sane (:data:`BOUNDS`), else 0."""
    k, z, r1, _, _, _, _ = rk4.offsets(p)
    state[n, S.z_s], state[n, S.v_s], state[n, S.z_u], state[n, S.v_u] = x0, x1, x2, x3
    sane = _within_bounds(x0, x1, x2, x3)
    for m in range(k):
        state[n, S_SIZE + m] = row[z + m]
        sane = sane and math.isfinite(row[z + m])
    state[n, S.current] = i
    end = state[n, S.time] + p[P.period]
    state[n, S.time] = end
    forces = evaluate(force, p, row, x0, x1, x2, x3, z, r1, road_z, road_v)
    sane = sane and abs(forces[0]) < BOUNDS[2] and abs(forces[1]) < BOUNDS[2]
    q = int(p[P.work_quantities])
    quantities(row, q, p, state, n, x0, x1, x2, x3, forces, road_z, i, cmd, clipped, end)
    measure(row, q, p, state, keys, n, False)
    write_outputs(p, row, q, int(p[P.work_terms]), int(p[P.substeps]), out, n)
    return 0 if sane else 1


@jit
def _within_bounds(z_s, v_s, z_u, v_u):
    """Whether the car's state is finite and inside :data:`BOUNDS`."""
    return (
        abs(z_s) < BOUNDS[0] and abs(z_u) < BOUNDS[0] and abs(v_s) < BOUNDS[1]
        and abs(v_u) < BOUNDS[1]
    )  # fmt: skip


@called
def write_outputs(p, row, q, sums, steps, out, n):
    """Out row of car n from the quantities at row[q:] and the reward sums at row[sums:] over
    ``steps`` samples, at the columns the output layout packed
    (:class:`mr_suspension_env.engine.outputs.OutputLayout`): the observation, the reward, its
    terms and the info values."""
    obs, terms, info = int(p[P.obs_table]), int(p[P.term_table]), int(p[P.info_table])
    first_obs, first_term, first_info = (
        int(p[P.out_observation]), int(p[P.out_terms]), int(p[P.out_info])
    )  # fmt: skip
    for k in range(int(p[obs])):
        e = entry(obs, k, OBS_SIZE)
        out[n, first_obs + k] = row[q + int(p[e + OBS_ENTRY.quantity])] / p[e + OBS_ENTRY.scale]
    total = 0.0
    for k in range(int(p[terms])):
        e = entry(terms, k, TERM_SIZE)
        value = -p[e + TERM_ENTRY.weight] * row[sums + k] / steps if steps else 0.0
        out[n, first_term + k] = value
        total += value
    out[n, int(p[P.out_reward])] = total
    for k in range(int(p[info])):
        out[n, first_info + k] = row[q + int(p[entry(info, k, 1)])]


@called
def finite_actions(action):
    for n in range(action.shape[0]):
        if not math.isfinite(action[n]):
            return False
    return True
