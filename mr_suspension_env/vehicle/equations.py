"""The quarter car's equations of motion: the one definition every path uses.

States are measured from static equilibrium: body position z_s and velocity v_s, wheel
position z_u and velocity v_u; road elevation z_r and velocity v_r. The suspension deflection
is d = z_s - z_u (positive = extension); the damper sees r d and r dd/dt (r the motion ratio)
and its force F (> 0 resists extension) acts on the wheel axis as r F:

    m_s a_s = -k_s d - r (F + F_bs)
    m_u a_u =  k_s d + r (F + F_bs) - F_t,      F_t = min(k_t (z_u - z_r) + c_t (v_u - v_r), N_0)

F_bs is the bump stop on the damper axis beyond half the stroke; N_0 = (m_s + m_u) g is the
static tyre load and the tyre load N = N_0 - F_t never goes negative (the tyre cannot pull).

The functions use only arithmetic and numpy ufuncs, so the same code runs compiled on scalars
inside the kernels and, through ``.py_func``, on numpy arrays
(:func:`mr_suspension_env.vehicle.evaluate`).
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import P


def pack(p: np.ndarray, vehicle) -> None:
    """Write a :class:`~mr_suspension_env.vehicle.QuarterCarParams` into the vector ``p``."""
    p[P.inv_sprung_mass] = 1.0 / vehicle.sprung_mass
    p[P.inv_unsprung_mass] = 1.0 / vehicle.unsprung_mass
    p[P.spring_stiffness] = vehicle.spring_stiffness
    p[P.tyre_stiffness] = vehicle.tyre_stiffness
    p[P.tyre_damping] = vehicle.tyre_damping
    p[P.motion_ratio] = vehicle.motion_ratio
    p[P.half_stroke] = vehicle.half_stroke
    p[P.bump_stop_stiffness] = vehicle.bump_stop_stiffness
    p[P.static_load] = vehicle.static_tyre_load
    p[P.coil_time_constant] = vehicle.coil_time_constant
    p[P.coil_resistance] = vehicle.coil_resistance
    p[P.damper_force_scale] = vehicle.damper_force_scale


@jit
def damper_motion(p, z_s, v_s, z_u, v_u):
    """Displacement [m] and velocity [m/s] on the damper axis."""
    r = p[P.motion_ratio]
    return r * (z_s - z_u), r * (v_s - v_u)


@jit
def accelerations(p, z_s, v_s, z_u, v_u, damper_force, road_z, road_v):
    """(a_s, a_u [m/s^2], bump-stop force [N, damper axis], tyre load [N]) of the car."""
    r = p[P.motion_ratio]
    d_damper = r * (z_s - z_u)
    over = np.abs(d_damper) - p[P.half_stroke]
    bump_stop = p[P.bump_stop_stiffness] * np.sign(d_damper) * np.maximum(over, 0.0)
    suspension = p[P.spring_stiffness] * (z_s - z_u) + r * (damper_force + bump_stop)
    tyre = p[P.tyre_stiffness] * (z_u - road_z) + p[P.tyre_damping] * (v_u - road_v)
    tyre = np.minimum(tyre, p[P.static_load])
    body = -suspension * p[P.inv_sprung_mass]
    wheel = (suspension - tyre) * p[P.inv_unsprung_mass]
    return body, wheel, bump_stop, p[P.static_load] - tyre
