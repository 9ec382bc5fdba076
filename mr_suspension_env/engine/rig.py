"""A damper test machine: drive any damper model along a prescribed motion.

The paper characterised its damper on a hydraulic fatigue machine with sinusoids of +-25 mm
at 0.5-1.5 Hz (u = A cos 2 pi f t, :func:`mr_suspension_env.dampers.motion.sinusoid`).
:func:`drive` runs a model along a motion with the compiled force and integrator the
environments use, and :func:`steady_loop` gives one steady cycle of a sinusoid.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import jit
from mr_suspension_env.dampers.base import (
    DamperModel,
    FloatArray,
    as_finite,
    broadcast_inputs,
)
from mr_suspension_env.dampers.forms import form_name
from mr_suspension_env.dampers.motion import sinusoid
from mr_suspension_env.engine import rk4
from mr_suspension_env.engine.kernels import kernels
from mr_suspension_env.engine.params import damper_vector


def drive(
    damper: DamperModel,
    displacement_m: ArrayLike,
    velocity_m_s: ArrayLike,
    current_a: ArrayLike,
    dt: float,
    state0: ArrayLike | None = None,
    substeps: int = 1,
    return_state: bool = False,
) -> FloatArray | tuple[FloatArray, FloatArray]:
    """Drive ``damper`` along sampled motion and return the force [N] at every sample.

    Time runs along axis 0 (further axes are a batch). Internal states start at ``state0``
    (default: at rest, never moved) and are integrated with classical Runge-Kutta, ``substeps``
    steps per sample interval, the motion and current interpolated linearly in between. The
    force at sample k uses the state at sample k. With ``return_state`` the state history
    (shape ``force.shape + (state_size,)``) is returned too. Runs the damper's compiled form
    (:func:`drive_kernel`), the integrator the environments use.
    """
    if not dt > 0 or int(substeps) != substeps or substeps < 1:
        raise ValueError(f"need dt > 0 s and substeps >= 1; got dt={dt}, substeps={substeps}")
    d, v, i = broadcast_inputs(
        displacement=as_finite("displacement_m", displacement_m),
        velocity=as_finite("velocity_m_s", velocity_m_s),
        current=damper.check_current(current_a),
    )
    if d.ndim == 0:
        raise ValueError("drive needs samples along a time axis; got scalars")
    batch, k = d.shape[1:], damper.state_size
    z = damper.initial_state(batch) if state0 is None else as_finite("state0", state0)
    if z.shape != (*batch, k):
        raise ValueError(f"state0 must have shape {(*batch, k)}; got {z.shape}")
    points = math.prod(batch)
    flat = [np.ascontiguousarray(a.reshape(d.shape[0], points)) for a in (d, v, i)]
    forces = np.empty((d.shape[0], points))
    states = np.empty((d.shape[0], points, k))
    p, work = damper_vector(damper)
    kernels(form_name(damper)).drive(
        p, *flat, np.ascontiguousarray(z.reshape(points, k)), int(substeps), float(dt), forces,
        states, work,
    )  # fmt: skip
    force = forces.reshape(d.shape)
    return (force, states.reshape((*d.shape, k))) if return_state else force


def steady_loop(
    damper: DamperModel,
    amplitude: float,
    frequency: float,
    current: ArrayLike,
    samples_per_cycle: int = 1000,
    warmup_cycles: int = 3,
    substeps: int = 1,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One steady cycle of u = A cos(2 pi f t): displacement [m], velocity [m/s], force [N].

    Models with internal states are driven from rest for ``warmup_cycles`` first (the paper
    evaluates its 20th cycle); ``current`` may be an array, which adds trailing batch axes.
    """
    cycles = 1 + (warmup_cycles if damper.state_size else 0)
    _, d, v = sinusoid(amplitude, frequency, cycles, samples_per_cycle)
    i = np.asarray(current, dtype=float)
    d_b = d.reshape(d.shape + (1,) * i.ndim)
    v_b = v.reshape(d_b.shape)
    force = drive(damper, d_b, v_b, i, 1 / (samples_per_cycle * frequency), substeps=substeps)
    last = slice((cycles - 1) * samples_per_cycle, None)
    return d[last], v[last], force[last]


@jit(inline="always")  # takes the damper's functions: see base.jit
def drive_kernel(prepare, force, p, d, v, i, z0, substeps, dt, forces, states, work):
    """The compiled rig that :func:`drive` runs: a damper along prescribed motion, no car.

    ``d`` [m], ``v`` [m/s] and ``i`` [A] are (K, M): K samples ``dt`` [s] apart of M motions;
    the damper states start at ``z0`` (M, k) and advance by ``substeps`` RK4 steps per sample
    interval, the motion and current interpolated linearly in between. Writes the force [N]
    at every sample, from the state there, into ``forces`` (K, M) and the states into
    ``states`` (K, M, k).
    """
    k, z, r1, _, _, _, _ = rk4.offsets(p)
    samples = d.shape[0]
    for m in range(d.shape[1]):
        for c in range(k):
            work[z + c] = z0[m, c]
        for s in range(samples):
            for c in range(k):
                states[s, m, c] = work[z + c]
            prepare(p, work, i[s, m])
            forces[s, m] = force(p, work, d[s, m], v[s, m], z, r1)[0]
            if s + 1 == samples or k == 0:
                continue
            for sub in range(substeps):
                _rig_step(prepare, force, p, d, v, i, s, m, sub, substeps, dt / substeps, work)


@jit(inline="always")  # takes the damper's functions: see base.jit
def _rig_step(prepare, force, p, d, v, i, s, m, sub, substeps, h, work):
    """RK4 step ``sub`` of ``substeps`` between samples s and s + 1 of motion m: the motion and
    current interpolated linearly at the stage times."""
    k, z, r1, r2, r3, r4, zt = rk4.offsets(p)

    def at(x, fraction):  # x interpolated between samples s and s + 1
        return (1 - fraction) * x[s, m] + fraction * x[s + 1, m]

    a, b, c = sub / substeps, (sub + 0.5) / substeps, (sub + 1) / substeps
    prepare(p, work, at(i, a))
    force(p, work, at(d, a), at(v, a), z, r1)
    prepare(p, work, at(i, b))
    rk4.along(work, zt, z, 0.5 * h, r1, k)
    force(p, work, at(d, b), at(v, b), zt, r2)
    rk4.along(work, zt, z, 0.5 * h, r2, k)
    force(p, work, at(d, b), at(v, b), zt, r3)
    prepare(p, work, at(i, c))
    rk4.along(work, zt, z, h, r3, k)
    force(p, work, at(d, c), at(v, c), zt, r4)
    rk4.advance(p, work, h)
