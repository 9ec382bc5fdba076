"""The inverse damper model: the coil current that gives a desired force.

Semi-active controllers decide a force and need the current that makes the damper produce
it at the present displacement and velocity. :func:`current_for_force` finds it for any
damper with a compiled form (the ANFIS, the LuGre and the linear model), for a whole batch of
points in one compiled call (the kernel ``inverse``), from the same compiled force the
simulation runs:

1. the force at ``grid`` currents evenly spaced over the damper's range (0.05 A apart by
   default) at every point;
2. where the desired force lies between the forces of two neighbouring grid currents, the
   current is refined inside the lowest such interval by regula falsi (Illinois variant) to
   a force error below 1 % of the desired force. Where the force is not monotone in
   current several currents may give the same force: the lowest is returned, the one that
   costs the least coil power;
3. where no current reaches the desired force, the current whose force is nearest, from the
   grid and a grid five times finer around its best current: for a force beyond the reachable
   range the nearer end of it, and 0 A (as a rule) for a force that would have to push
   rather than resist the motion, which a semi-active damper cannot do.

Models with internal states (LuGre) take their present state; when it is unknown, as for a
controller that only measures the damper's motion, ``state=None`` uses the state of steady
motion at the present velocity for each candidate current: the kernel form's ``sliding``
function (for the package's dampers the same formula as
:meth:`~mr_suspension_env.dampers.base.DamperModel.sliding_state`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import compile_announced, jit
from mr_suspension_env.dampers.base import DamperModel, FloatArray, as_finite, broadcast_inputs
from mr_suspension_env.dampers.forms import form_name
from mr_suspension_env.engine import rk4
from mr_suspension_env.engine.kernels import kernels
from mr_suspension_env.engine.params import damper_vector

#: Regula falsi iterations after the grid at most, and the force error [relative] they stop at.
ITERATIONS = 20
TOLERANCE = 1e-2


class CompiledForce:
    """The damper's compiled force [N] at displacements d (m,) [m], velocities v (m,) [m/s] and
    currents (m, j) [A], with the states ``state`` (m, k) or, if None, the sliding state; its
    ``p`` and ``work`` are what the damper's kernels take, ``inverse`` the compiled inverse
    model (what :func:`current_for_force` calls)."""

    def __init__(self, damper: DamperModel) -> None:
        self.damper = damper
        self.p, self.work = damper_vector(damper)
        compiled = kernels(form_name(damper))
        self.kernel, self.inverse = compiled.forces, compiled.inverse

    def __call__(
        self, d: FloatArray, v: FloatArray, currents: FloatArray, state: FloatArray | None
    ) -> FloatArray:
        m, k = currents.shape[0], self.damper.state_size
        known = state is not None and k > 0
        states = np.ascontiguousarray(state if known else np.zeros((m, k)), dtype=float)
        out = np.empty(currents.shape)
        compile_announced(self.kernel, self.p, d, v, currents, states, known, out, self.work)
        return out


_CACHE: dict[int, CompiledForce] = {}


def compiled_force(damper: DamperModel) -> CompiledForce:
    """The damper's :class:`CompiledForce`, built once per damper."""
    forces = _CACHE.get(id(damper))
    if forces is None or forces.damper is not damper:
        forces = _CACHE[id(damper)] = CompiledForce(damper)
    return forces


def current_for_force(
    damper: DamperModel,
    force: ArrayLike,
    displacement: ArrayLike,
    velocity: ArrayLike,
    state: ArrayLike | None = None,
    grid: int = 17,
) -> FloatArray:
    """The current [A] in the damper's range whose force [N] at ``displacement`` [m] and
    ``velocity`` [m/s] is nearest ``force`` (see the module docstring for how), for every point
    at once in one compiled call. Arguments broadcast; ``state`` has shape ``broadcast shape +
    (state_size,)``."""
    f, d, v = broadcast_inputs(
        force=as_finite("force", force),
        displacement=as_finite("displacement", displacement),
        velocity=as_finite("velocity", velocity),
    )
    if int(grid) != grid or grid < 2:
        raise ValueError(f"grid must be an integer >= 2; got {grid}")
    shape = f.shape
    f, d, v = (np.ascontiguousarray(a, dtype=float).ravel() for a in (f, d, v))
    k = damper.state_size
    known = state is not None and k > 0
    if known:
        z = as_finite("state", state).reshape(-1, k)
        if z.shape[0] != f.size:
            raise ValueError(f"state must have shape {(*shape, k)}; got {np.shape(state)}")
    else:
        z = np.zeros((f.size, k))
    lo, hi = damper.current_range
    currents = np.linspace(lo, hi, int(grid))
    step = currents[1] - currents[0]
    finer = np.linspace(-step, step, 11)  # around the best grid current, where none brackets
    forces = compiled_force(damper)
    out = np.empty(f.size)
    compile_announced(
        forces.inverse, forces.p, f, d, v, np.ascontiguousarray(z, dtype=float), known,
        currents, finer, out, forces.work,
    )  # fmt: skip
    return out.reshape(shape)


@jit(inline="always")  # takes the damper's functions: see base.jit
def inverse_kernel(prepare, force, sliding, p, f, d, v, states, known, currents, finer, out, work):
    """out[m]: the current [A] for the force f[m] [N] at d[m] [m], v[m] [m/s] (the compiled
    part of :func:`current_for_force`): the grid ``currents``, then regula falsi inside the
    lowest bracketing interval, or the nearest force on the grid and the offsets ``finer``
    around its best grid current."""
    gaps = np.empty(currents.size)
    for m in range(f.size):
        at = (d[m], v[m], states[m], known)
        first, best, spread = _scan(prepare, force, sliding, p, work, at, f[m], currents, gaps)
        if first < 0:  # no current reaches f[m]
            candidates = currents[best] + finer
            out[m] = _nearest(prepare, force, sliding, p, work, at, f[m], currents, candidates)
        else:
            tolerance = TOLERANCE * abs(f[m]) + 1e-9 * spread
            out[m] = _regula_falsi(prepare, force, sliding, p, work, at, f[m], currents, first,
                                   gaps, tolerance)  # fmt: skip


@jit(inline="always")  # takes the damper's functions: see base.jit
def _force(prepare, force, sliding, p, work, at, i):
    """The force [N] at the current i [A] and the point ``at``: (d [m], v [m/s], the states
    (k,), whether they are known (else the sliding state at v))."""
    d, v, states, known = at
    k, z, r1, _, _, _, _ = rk4.offsets(p)
    prepare(p, work, i)
    if known:
        for c in range(k):
            work[z + c] = states[c]
    else:
        sliding(p, work, v, z)
    return force(p, work, d, v, z, r1)[0]


@jit(inline="always")  # takes the damper's functions: see base.jit
def _scan(prepare, force, sliding, p, work, at, wanted, currents, gaps):
    """The gaps to the desired force ``wanted`` [N] at the grid currents into ``gaps``; (the
    index of the lowest interval whose ends bracket it or -1, the index of the grid current
    nearest it, the range of the forces [N])."""
    best, low, high, first = 0, np.inf, -np.inf, -1
    for j in range(currents.size):
        table = _force(prepare, force, sliding, p, work, at, currents[j])
        gaps[j] = table - wanted
        low, high = min(low, table), max(high, table)
        if abs(gaps[j]) < abs(gaps[best]):
            best = j
        if first < 0 and j > 0 and (gaps[j - 1] <= 0) != (gaps[j] <= 0):
            first = j - 1
    return first, best, high - low


@jit(inline="always")  # takes the damper's functions: see base.jit
def _nearest(prepare, force, sliding, p, work, at, wanted, currents, candidates):
    """The candidate current (clipped to the grid's range) whose force is nearest ``wanted``
    [N]; the first of equals."""
    lo, hi = currents[0], currents[-1]
    chosen, nearest = min(max(candidates[0], lo), hi), np.inf
    for j in range(candidates.size):
        c = min(max(candidates[j], lo), hi)
        gap = abs(_force(prepare, force, sliding, p, work, at, c) - wanted)
        if gap < nearest:
            chosen, nearest = c, gap
    return chosen


@jit(inline="always")  # takes the damper's functions: see base.jit
def _regula_falsi(prepare, force, sliding, p, work, at, wanted, currents, first, gaps, tolerance):
    """The current inside the grid interval ``first`` where the force is within ``tolerance``
    of ``wanted`` [N]: regula falsi (Illinois variant), at most :data:`ITERATIONS` steps."""
    lo, hi = currents[0], currents[-1]
    a, b, ga, gb = currents[first], currents[first + 1], gaps[first], gaps[first + 1]
    c = a
    for _ in range(ITERATIONS):
        c = min(max(a - ga * (b - a) / (gb - ga), lo), hi)
        gc = _force(prepare, force, sliding, p, work, at, c) - wanted
        if abs(gc) <= tolerance:
            break
        if (gc <= 0) == (ga <= 0):  # c replaces a; halve the end that stays
            a, ga, gb = c, gc, gb * 0.5
        else:
            b, gb, ga = c, gc, ga * 0.5
    return c


@jit(inline="always")  # takes the damper's functions: see base.jit
def forces_kernel(prepare, force, sliding, p, d, v, currents, states, known, out, work):
    """The damper force [N] at displacement d[m] [m], velocity v[m] [m/s] and each current
    currents[m, j] [A], with the internal states states[m] if ``known``, else the sliding
    state: out[m, j] (the compiled part of :class:`CompiledForce`)."""
    for m in range(d.shape[0]):
        at = (d[m], v[m], states[m], known)
        for j in range(currents.shape[1]):
            out[m, j] = _force(prepare, force, sliding, p, work, at, currents[m, j])
