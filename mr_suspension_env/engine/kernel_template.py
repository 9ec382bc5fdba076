"""The compiled entry points of the simulation core, for one damper form.

:mod:`mr_suspension_env.engine.kernels` copies this file into its cache once per damper form,
with the import of the form's functions (the line under ``# the damper form:``) naming that
form, and numba caches the compiled kernels next to each copy. As it stands here the file
names the linear damper's form, so it imports and compiles as an ordinary module.
"""

import numba
import numpy as np

from mr_suspension_env.base.records import M, P, S

# the damper form:
from mr_suspension_env.dampers.linear import force, prepare, sliding, stiffness
from mr_suspension_env.engine import adjoint as _adjoint
from mr_suspension_env.engine import body_adjoint as _body_adjoint
from mr_suspension_env.engine import body_period as _body
from mr_suspension_env.engine import inverse as _inverse
from mr_suspension_env.engine import period as _period
from mr_suspension_env.engine import rig as _rig
from mr_suspension_env.engine import rk4
from mr_suspension_env.engine.body_records import BS, BW
from mr_suspension_env.engine.observe import measure, quantities
from mr_suspension_env.roads.kernel import road_at

_OPTIONS = {"cache": True, "error_model": "numpy"}


# The two compositions that call the damper form's functions: a period of one car (the named
# steps of mr_suspension_env.engine.period in order) and a look at one car. They live here, where
# the damper's functions are globals, so that each compiles once on its own and is called:
# numba cannot cache a kernel that hands a compiled function to one it calls rather than
# inlines, and inlining them (with everything inlined into them) took far longer to compile.
# Without reference counting, as base.jit.called: nothing in them allocates.
@numba.njit(_nrt=False, **_OPTIONS)
def period(p, state, keys, road_in, action, refine, out, work, n):
    """Advance car n by one control period and write its output row; returns 1 if its state
    became non-finite or left its physical bounds (:data:`~mr_suspension_env.engine.period.
    BOUNDS`), else 0.

    ``refine`` 0 lets the car refine each nominal RK4 step from the state at its start, so
    that a damper state that stiffens within the period is followed; a positive ``refine``
    fixes the refinement for the whole period (roads sampled in numpy need their stage times
    before the step)."""
    row = work[n]
    cmd, clipped = _period.command(p, action[n])
    state[n, S.metrics + M.clips] += 1.0 if clipped else 0.0
    _period.load_damper_states(p, state, row, n)
    sums = int(p[P.work_terms])
    for k in range(int(p[int(p[P.term_table])])):
        row[sums + k] = 0.0
    x0, x1, x2, x3 = state[n, S.z_s], state[n, S.v_s], state[n, S.z_u], state[n, S.v_u]
    i0, t = state[n, S.current], state[n, S.time]
    i, road_z, road_v, ts = _period.stage(p, state, keys, road_in, n, 0, 0.0, t, cmd, i0)
    prepare(p, row, i)
    _, z, r1, _, _, _, _ = rk4.offsets(p)
    for s in range(int(p[P.substeps])):
        m = refine if refine else _period.refined(stiffness, p, row, x0, x1, x2, x3)
        for r in range(m):
            forces = _period.evaluate(force, p, row, x0, x1, x2, x3, z, r1, road_z, road_v)
            if r == 0:  # metrics and reward terms sample at the nominal step rate
                _period.sample(p, state, row, n, x0, x1, x2, x3, forces, road_z, i, cmd, clipped,
                               ts)  # fmt: skip
            x0, x1, x2, x3, i, road_z, road_v, ts = _period.rk4_step(
                prepare, force, p, state, keys, road_in, n, row, s, r, m, t, cmd, i0,
                x0, x1, x2, x3, forces,
            )  # fmt: skip
    return _period.finish(force, p, state, keys, row, out, n, x0, x1, x2, x3, i, road_z, road_v,
                          cmd, clipped)  # fmt: skip


@numba.njit(_nrt=False, **_OPTIONS)
def look_at(p, state, keys, road_in, out, work, n):
    """Car n's observation and info values at its present state, without stepping (what a
    reset returns); the reward columns are zero."""
    row = work[n]
    _period.load_damper_states(p, state, row, n)
    _, z, r1, _, _, _, _ = rk4.offsets(p)
    x0, x1, x2, x3 = state[n, S.z_s], state[n, S.v_s], state[n, S.z_u], state[n, S.v_u]
    i, t = state[n, S.current], state[n, S.time]
    road_z, road_v = road_at(p, state, keys, road_in, n, 0, t)
    prepare(p, row, i)
    forces = _period.evaluate(force, p, row, x0, x1, x2, x3, z, r1, road_z, road_v)
    q = int(p[P.work_quantities])
    quantities(row, q, p, state, n, x0, x1, x2, x3, forces, road_z, i, i, False, t)
    measure(row, q, p, state, keys, n, True)
    _period.write_outputs(p, row, q, 0, 0, out, n)


# The environment's kernels below take ``params``, a table of parameter vectors: one row per
# car (domain randomisation draws each car's own), or one row that all cars share; car n reads
# row n % rows. The other kernels take one vector ``p``.


# The periods of the cars first, ..., last - 1, called by both stepping kernels.
@numba.njit(_nrt=False, **_OPTIONS)
def periods(params, state, keys, road_in, action, refine, out, work, first, last):
    bad, rows = 0, params.shape[0]
    for n in range(first, last):
        bad += period(params[n % rows], state, keys, road_in, action, refine, out, work, n)
    return bad


@numba.njit(**_OPTIONS)
def step_serial(params, state, keys, road_in, action, refine, out, work):
    """One period of every car, one after the other on the calling thread; -1 if an action
    is not finite, else the number of cars whose state became non-finite."""
    if not _period.finite_actions(action):
        return -1
    # int64 bounds: the same compiled periods as step_many's
    return periods(params, state, keys, road_in, action, refine, out, work, numba.int64(0),
                   numba.int64(state.shape[0]))  # fmt: skip


@numba.njit(parallel=True, **_OPTIONS)
def step_many(params, state, keys, road_in, action, refine, out, work):
    """One period of every car, in parallel (up to 64 blocks of cars, shared out among the
    threads); -1 if an action is not finite, else the number of cars whose state became
    non-finite."""
    if not _period.finite_actions(action):
        return -1
    cars = state.shape[0]
    blocks = min(cars, 64)
    bad = 0
    for b in numba.prange(blocks):  # b is unsigned: periods compiles for int64 bounds
        first, last = numba.int64(b * cars // blocks), numba.int64((b + 1) * cars // blocks)
        bad += periods(params, state, keys, road_in, action, refine, out, work, first, last)
    return bad


@numba.njit(**_OPTIONS)
def look(params, state, keys, road_in, out, work, cars):
    for n in cars:
        look_at(params[n % params.shape[0]], state, keys, road_in, out, work, n)


@numba.njit(**_OPTIONS)
def refinement(params, state, work):
    most = 1
    for n in range(state.shape[0]):
        p = params[n % params.shape[0]]
        most = max(most, _period.refinement(prepare, stiffness, p, state, work, n))
    return most


@numba.njit(**_OPTIONS)
def drive(p, d, v, i, z, substeps, dt, forces, states, work):
    _rig.drive_kernel(prepare, force, p, d, v, i, z, substeps, dt, forces, states, work)


@numba.njit(**_OPTIONS)
def forces(p, d, v, currents, states, known, out, work):
    _inverse.forces_kernel(prepare, force, sliding, p, d, v, currents, states, known, out, work)


@numba.njit(**_OPTIONS)
def inverse(p, f, d, v, states, known, currents, finer, out, work):
    _inverse.inverse_kernel(prepare, force, sliding, p, f, d, v, states, known, currents, finer,
                            out, work)  # fmt: skip


# The commanded ride of mr_suspension_env.engine.adjoint: in parallel over the cars for the
# clairvoyant bound's long rides; on one thread for a receding-horizon plan's short ones, called
# many times a control period between the environment's steps (a parallel region each call
# costs more than it saves there, and its threads spin against the environment's).
@numba.njit(parallel=True, **_OPTIONS)
def ride(p, commands, start, road_z, road_v, samples, jac, work):
    for n in numba.prange(commands.shape[0]):
        _adjoint.forward(prepare, force, p, commands, start, road_z, road_v, samples, jac, work,
                         n)  # fmt: skip


@numba.njit(**_OPTIONS)
def ride_serial(p, commands, start, road_z, road_v, samples, jac, work):
    for n in range(commands.shape[0]):
        _adjoint.forward(prepare, force, p, commands, start, road_z, road_v, samples, jac, work,
                         n)  # fmt: skip


# ------------------------------------------------------------------ the half and full car
# The same compositions for a body on corners (mr_suspension_env.engine.body_period): ``p`` the
# damper, the period and the action (the quarter car's vector), ``b`` the vehicle and the ride,
# ``grid`` each car's road tracks, ``work`` a row for the car and one for each damper.
@numba.njit(_nrt=False, **_OPTIONS)
def body_evaluate(p, b, work, n, x, xo, z, rate, k):
    _body.evaluate(force, p, b, work, n, x, xo, z, rate, k)


@numba.njit(_nrt=False, **_OPTIONS)
def body_prepare(p, b, work, n):
    _body.prepare_all(prepare, p, b, work, n)


@numba.njit(_nrt=False, **_OPTIONS)
def body_period(p, b, state, keys, grid, action, out, work, n):
    """Advance car n by one control period and write its output row; 1 if its state became
    non-finite or left its physical bounds, else 0."""
    _body.begin(p, b, state, action, work, n)
    _body.load(p, b, state, work, n)
    w = work[n, 0]
    t = state[n, BS.time]
    _body.stage_inputs(p, b, state, grid, work, n, 0.0, t)
    body_prepare(p, b, work, n)
    _, z, r1, _, _, _, _ = rk4.offsets(p)
    substeps = int(p[P.substeps])
    first = np.int64(0)  # a variable, not a literal: see body_period.rk4_step
    for s in range(substeps):
        m = _body.refined(stiffness, p, b, work, n)
        for r in range(m):
            body_evaluate(p, b, work, n, w, BW.x0, z, r1, first)
            if r == 0:  # metrics and reward terms sample at the nominal step rate
                _body.sample(p, b, state, work, n)
            _body.rk4_step(body_evaluate, body_prepare, p, b, state, grid, work, n, s, r, m, t)
    state[n, BS.time] = t + p[P.period]
    body_evaluate(p, b, work, n, w, BW.x0, z, r1, first)
    sane = _body.store(p, b, state, work, n)
    _body.quantities(p, b, state, keys, work, out, n)
    _body.rewards(p, b, out, work, n, substeps)
    return 0 if sane else 1


@numba.njit(_nrt=False, **_OPTIONS)
def body_look_at(p, b, state, keys, grid, out, work, n):
    """Car n's quantities at its present state, without stepping (what a reset returns)."""
    _body.load(p, b, state, work, n)
    w = work[n, 0]
    for c in range(_body.corners(b)):
        w[BW.command + c] = w[BW.i0 + c]
    w[BW.clipped] = 0.0
    _body.stage_inputs(p, b, state, grid, work, n, 0.0, state[n, BS.time])
    body_prepare(p, b, work, n)
    _, z, r1, _, _, _, _ = rk4.offsets(p)
    body_evaluate(p, b, work, n, w, BW.x0, z, r1, np.int64(0))
    _body.quantities(p, b, state, keys, work, out, n)
    _body.rewards(p, b, out, work, n, 0)


@numba.njit(_nrt=False, **_OPTIONS)
def body_periods(p, b, state, keys, grid, action, out, work, first, last):
    bad = 0
    for n in range(first, last):
        bad += body_period(p, b, state, keys, grid, action, out, work, n)
    return bad


@numba.njit(**_OPTIONS)
def body_step_serial(p, b, state, keys, grid, action, out, work):
    """One period of every car on the calling thread; -1 if an action is not finite, else
    the number of cars whose state became non-finite."""
    if not _body.finite_actions(action):
        return -1
    return body_periods(p, b, state, keys, grid, action, out, work, numba.int64(0),
                        numba.int64(state.shape[0]))  # fmt: skip


@numba.njit(parallel=True, **_OPTIONS)
def body_step_many(p, b, state, keys, grid, action, out, work):
    """One period of every car, in parallel; -1 if an action is not finite, else the number of
    cars whose state became non-finite."""
    if not _body.finite_actions(action):
        return -1
    cars = state.shape[0]
    blocks = min(cars, 64)
    bad = 0
    for k in numba.prange(blocks):
        first, last = numba.int64(k * cars // blocks), numba.int64((k + 1) * cars // blocks)
        bad += body_periods(p, b, state, keys, grid, action, out, work, first, last)
    return bad


@numba.njit(**_OPTIONS)
def body_look(p, b, state, keys, grid, out, work, cars):
    for n in cars:
        body_look_at(p, b, state, keys, grid, out, work, n)


# The commanded ride of a half or full car (mr_suspension_env.engine.body_adjoint), as the quarter
# car's above: in parallel for the bound, on one thread for a plan.
@numba.njit(parallel=True, **_OPTIONS)
def body_ride(p, b, commands, start, road_z, road_v, samples, jac, work):
    for n in numba.prange(commands.shape[0]):
        _body_adjoint.forward(prepare, force, p, b, commands, start, road_z, road_v, samples, jac,
                              work, n)  # fmt: skip


@numba.njit(**_OPTIONS)
def body_ride_serial(p, b, commands, start, road_z, road_v, samples, jac, work):
    for n in range(commands.shape[0]):
        _body_adjoint.forward(prepare, force, p, b, commands, start, road_z, road_v, samples, jac,
                              work, n)  # fmt: skip


@numba.njit(**_OPTIONS)
def body_road_stages(b, grid, times, road_z, road_v):
    """Each wheel's road (elevation [m], velocity [m/s]) at the times [s] (steps, 3) on each
    car's grid, to road_z, road_v (cars, steps, 3, corners): where a commanded ride reads it."""
    for n in range(grid.shape[0]):
        _body_adjoint.wheel_roads(b, grid, n, times, road_z, road_v)
