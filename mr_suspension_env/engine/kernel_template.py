"""The compiled entry points of the simulation core, for one damper form.

:mod:`mr_suspension_env.engine.kernels` copies this file into its cache once per damper form,
with the import of the form's functions (the line marked ``# the damper form``) naming that
form, and numba caches the compiled kernels next to each copy. As it stands here the file
names the linear damper's form, so it imports and compiles as an ordinary module.
"""

import numba

from mr_suspension_env.dampers.linear import force, prepare, stiffness  # the damper form
from mr_suspension_env.engine import inverse as _inverse
from mr_suspension_env.engine import period as _period
from mr_suspension_env.engine import rig as _rig

_OPTIONS = {"cache": True, "error_model": "numpy"}


# One period of the cars first, ..., last - 1, compiled once and called by both stepping
# kernels (inlined into each, and into numba's parallel loop, it took several times as long to
# compile). Without reference counting, as base.jit.called: nothing in a period allocates.
@numba.njit(_nrt=False, **_OPTIONS)
def periods(p, state, keys, road_in, action, refine, out, work, first, last):
    bad = 0
    for n in range(first, last):
        bad += _period.period(
            prepare, force, stiffness, p, state, keys, road_in, action, refine, out, work, n
        )
    return bad


@numba.njit(**_OPTIONS)
def step_one(p, state, keys, road_in, action, refine, out, work):
    """One period of the single car of the arrays; -1 if the action is not finite."""
    if not _period.finite_actions(action):
        return -1
    # int64 bounds, not literals: the same compiled periods as step_many's
    return periods(p, state, keys, road_in, action, refine, out, work, numba.int64(0),
                   numba.int64(1))  # fmt: skip


@numba.njit(parallel=True, **_OPTIONS)
def step_many(p, state, keys, road_in, action, refine, out, work):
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
        bad += periods(p, state, keys, road_in, action, refine, out, work, first, last)
    return bad


@numba.njit(**_OPTIONS)
def look(p, state, keys, road_in, out, work, cars):
    for n in cars:
        _period.look(prepare, force, p, state, keys, road_in, out, work, n)


@numba.njit(**_OPTIONS)
def refinement(p, state, work):
    most = 1
    for n in range(state.shape[0]):
        most = max(most, _period.refinement(prepare, stiffness, p, state, work, n))
    return most


@numba.njit(**_OPTIONS)
def drive(p, d, v, i, z, substeps, dt, forces, states, work):
    _rig.drive_kernel(prepare, force, p, d, v, i, z, substeps, dt, forces, states, work)


@numba.njit(**_OPTIONS)
def forces(p, d, v, currents, states, out, work):
    _inverse.forces_kernel(prepare, force, p, d, v, currents, states, out, work)
