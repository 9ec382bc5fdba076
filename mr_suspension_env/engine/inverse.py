"""The inverse damper model: the coil current that gives a desired force.

Semi-active controllers decide a force and need the current that makes the damper produce
it at the present displacement and velocity. :func:`current_for_force` finds it for any
damper with a compiled form (the ANFIS, the LuGre and the linear model), vectorised, from the
same compiled force the simulation runs:

1. the force at ``grid`` currents evenly spaced over the damper's range (0.05 A apart by
   default) at every point;
2. where the desired force lies between the forces of two neighbouring grid currents, the
   current is refined inside the lowest such interval by regula falsi (Illinois variant) to
   a force error below 1 % of the desired force. Where the force is not monotone in
   current several currents may give the same force: the lowest is returned, the one that
   costs the least coil power;
3. where no current reaches the desired force, the current whose force is nearest, from the
   grid and a grid ten times finer around its best current: for a force beyond the reachable
   range the nearer end of it, and 0 A (as a rule) for a force that would have to push
   rather than resist the motion, which a semi-active damper cannot do.

Models with internal states (LuGre) take their present state; when it is unknown, as for a
controller that only measures the damper's motion, ``state=None`` uses
:meth:`~mr_suspension_env.dampers.base.DamperModel.sliding_state`, the state of steady motion
at the present velocity, for each candidate current.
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
    currents (m, j) [A], with the states ``state`` (m, k) or, if None, the sliding state."""

    def __init__(self, damper: DamperModel) -> None:
        self.damper = damper
        self.p, self.work = damper_vector(damper)
        self.kernel = kernels(form_name(damper)).forces

    def __call__(
        self, d: FloatArray, v: FloatArray, currents: FloatArray, state: FloatArray | None
    ) -> FloatArray:
        m, j = currents.shape
        k = self.damper.state_size
        if state is None:
            states = self.damper.sliding_state(v[:, None], currents)
        else:
            states = np.broadcast_to(state[:, None, :], (m, j, k))
        out = np.empty((m, j))
        states = np.ascontiguousarray(states, dtype=float).reshape(m, j, k)
        compile_announced(self.kernel, self.p, d, v, currents, states, out, self.work)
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
    ``velocity`` [m/s] is nearest ``force`` (see the module docstring for how). Arguments
    broadcast; ``state`` has shape ``broadcast shape + (state_size,)``."""
    f, d, v = broadcast_inputs(
        force=as_finite("force", force),
        displacement=as_finite("displacement", displacement),
        velocity=as_finite("velocity", velocity),
    )
    if int(grid) != grid or grid < 2:
        raise ValueError(f"grid must be an integer >= 2; got {grid}")
    shape = f.shape
    f, d, v = (np.ascontiguousarray(a, dtype=float).ravel() for a in (f, d, v))
    z = None
    if state is not None and damper.state_size:
        z = as_finite("state", state).reshape(-1, damper.state_size)
        if z.shape[0] != f.size:
            raise ValueError(
                f"state must have shape {(*shape, damper.state_size)}; got {np.shape(state)}"
            )
    forces = compiled_force(damper)

    lo, hi = damper.current_range
    currents = np.linspace(lo, hi, int(grid))
    table = forces(d, v, np.broadcast_to(currents, (f.size, currents.size)).copy(), z)
    gap = table - f[:, None]
    # the lowest interval whose ends bracket the desired force
    crosses = (gap[:, :-1] <= 0) != (gap[:, 1:] <= 0)
    bracketed = crosses.any(axis=1)
    first = np.argmax(crosses, axis=1)
    nearest = currents[np.argmin(np.abs(gap), axis=1)]
    far = np.flatnonzero(~bracketed)
    if far.size:  # the nearest force between grid currents: a finer grid around the best
        step = currents[1] - currents[0]
        local = np.clip(nearest[far, None] + np.linspace(-step, step, 11), lo, hi)
        zf = None if z is None else z[far]
        near = np.abs(forces(d[far], v[far], local, zf) - f[far, None])
        nearest[far] = local[np.arange(far.size), np.argmin(near, axis=1)]
    rows = np.flatnonzero(bracketed)
    out = nearest
    if rows.size:
        ends = currents[first[rows]], currents[first[rows] + 1]
        gaps = gap[rows, first[rows]], gap[rows, first[rows] + 1]
        tolerance = TOLERANCE * np.abs(f[rows]) + 1e-9 * np.ptp(table[rows], axis=1)
        zr = None if z is None else z[rows]
        out[rows] = _regula_falsi(
            forces, f[rows], d[rows], v[rows], zr, ends, gaps, tolerance, (lo, hi)
        )
    return out.reshape(shape)


def _regula_falsi(forces, f, d, v, z, ends, gaps, tolerance, bounds) -> FloatArray:
    """The currents inside the bracketing intervals ``ends`` (their force gaps ``gaps`` to the
    desired forces f) where the force is within ``tolerance`` of f: regula falsi, Illinois
    variant, each row on its own, at most :data:`ITERATIONS` steps."""
    (a, b), (ga, gb), (lo, hi) = ends, gaps, bounds
    best = np.where(np.abs(ga) < np.abs(gb), a, b)
    open_ = np.ones(f.size, dtype=bool)  # rows still iterating
    for _ in range(ITERATIONS):
        k = np.flatnonzero(open_)
        c = np.clip(a[k] - ga[k] * (b[k] - a[k]) / (gb[k] - ga[k]), lo, hi)
        zk = None if z is None else z[k]
        gc = forces(d[k], v[k], c[:, None], zk)[:, 0] - f[k]
        best[k] = c
        done = np.abs(gc) <= tolerance[k]
        open_[k[done]] = False
        if not open_.any():
            break
        keep = ~done
        k, c, gc = k[keep], c[keep], gc[keep]
        left = (gc <= 0) == (ga[k] <= 0)  # c replaces a; Illinois: halve the end that stays
        a[k], ga[k] = np.where(left, c, a[k]), np.where(left, gc, ga[k] * 0.5)
        b[k], gb[k] = np.where(left, b[k], c), np.where(left, gb[k] * 0.5, gc)
    return best


@jit(inline="always")  # takes the damper's functions: see base.jit
def forces_kernel(prepare, force, p, d, v, currents, states, out, work):
    """The damper force [N] at displacement d[m] [m], velocity v[m] [m/s] and each current
    currents[m, j] [A], with the internal states states[m, j]: out[m, j] (the compiled part of
    :class:`CompiledForce`)."""
    k, z, r1, _, _, _, _ = rk4.offsets(p)
    for m in range(d.shape[0]):
        for j in range(currents.shape[1]):
            for c in range(k):
                work[z + c] = states[m, j, c]
            prepare(p, work, currents[m, j])
            out[m, j] = force(p, work, d[m], v[m], z, r1)[0]
