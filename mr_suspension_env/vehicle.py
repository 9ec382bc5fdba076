"""The quarter car: parameters, equations of motion and the linear model for python-control.

States are measured from static equilibrium: body position z_s and
velocity, wheel position z_u and velocity; road elevation z_r. The suspension deflection is
d = z_s - z_u (positive = extension); the damper sees r d and r dd/dt, with r the motion
ratio, and its force acts on the wheel axis as r F. Equations:

    m_s a_s = -k_s d - r F_d - r F_bs
    m_u a_u =  k_s d + r F_d + r F_bs - F_t,      F_t = min(k_t (z_u - z_r) + c_t (v_u - v_r), N_0)

F_bs is the bump stop, acting on the damper axis when |r d| exceeds half the stroke;
N_0 = (m_s + m_u) g is the static tyre load, and the tyre load N = N_0 - F_t never goes
negative: the tyre cannot pull, so the wheel flies while it is off the ground.

Default vehicle
---------------
A compact passenger car's front corner: 300 kg sprung, 40 kg unsprung, a 20 kN/m wheel rate
(body mode 1.3 Hz on the spring alone), a 200 kN/m tyre (wheel hop near 12 Hz). These sit in
the usual ranges for passenger cars (ride frequencies of 1-1.5 Hz, wheel hop of 10-12 Hz,
unsprung-to-sprung mass ratio near 0.13; T. D. Gillespie, Fundamentals of Vehicle Dynamics,
SAE 1992, ch. 5). The paper's damper is a small one (30 mm bore, 70 mm stroke), so it is
mounted with a motion ratio of 0.5 (a typical double-wishbone lever): the wheel sees r^2 = 1/4
of its damping (about 2.1 kN s/m at 0 A and 6.4 kN s/m at 0.8 A, damping ratios near 0.4 and
1.3 on the body mode) and the damper strokes half the wheel travel, which keeps it inside the
ANFIS training ellipse on an ISO 8608 class C road at 20 m/s (see the README). The coil
current follows its command with a first-order lag of 15 ms: Koo, Goncalves and Ahmadian
measured time constants of 15.4 ms (on) and 13.9 ms (off) for an automotive MR damper
(ASME DETC2003/VIB-48435).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from mr_suspension_env.core import car
from mr_suspension_env.core.layout import DAMPER
from mr_suspension_env.dampers.base import DamperModel, FloatArray


@dataclass(frozen=True)
class QuarterCarParams:
    """Quarter-car parameters, SI units. Validated on construction."""

    sprung_mass: float = 300.0  # kg, body share of one corner
    unsprung_mass: float = 40.0  # kg, wheel, hub, brake and half the links
    spring_stiffness: float = 20e3  # N/m, suspension spring rate at the wheel
    tyre_stiffness: float = 200e3  # N/m, vertical tyre rate
    tyre_damping: float = 0.0  # N s/m, vertical tyre damping (small; 0 keeps invariant points)
    motion_ratio: float = 0.5  # damper stroke per unit of wheel travel
    damper_stroke: float = 0.070  # m, full stroke, centred at static equilibrium
    bump_stop_stiffness: float = 1.0e6  # N/m on the damper axis, beyond half the stroke
    coil_time_constant: float = 0.015  # s, first-order lag of the coil current
    coil_resistance: float = 5.0  # Ohm, for the electrical power metric (assumed)
    gravity: float = 9.81  # m/s^2

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            allowed_zero = f.name in ("tyre_damping", "coil_time_constant")
            if not math.isfinite(value) or value < 0 or (value == 0 and not allowed_zero):
                rule = ">= 0" if allowed_zero else "> 0"
                raise ValueError(
                    f"QuarterCarParams.{f.name} must be finite and {rule}; got {value}"
                )

    @property
    def static_tyre_load(self) -> float:
        """N_0 = (m_s + m_u) g [N]."""
        return (self.sprung_mass + self.unsprung_mass) * self.gravity

    @property
    def half_stroke(self) -> float:
        """Damper travel [m] from mid-stroke to either end."""
        return 0.5 * self.damper_stroke


class Forces(NamedTuple):
    """Forces and accelerations of one evaluation of the equations of motion (SI)."""

    body_acceleration: FloatArray  # m/s^2
    wheel_acceleration: FloatArray  # m/s^2
    damper_force: FloatArray  # N on the damper axis (> 0 resists extension)
    bump_stop_force: FloatArray  # N on the damper axis
    tyre_load: FloatArray  # N, total normal load (>= 0)
    damper_displacement: FloatArray  # m
    damper_velocity: FloatArray  # m/s


def evaluate(
    params: QuarterCarParams,
    damper: DamperModel,
    x: FloatArray,
    damper_state: FloatArray,
    current: FloatArray,
    road_z: FloatArray,
    road_v: FloatArray,
) -> tuple[Forces, FloatArray]:
    """The equations of motion for a batch: returns the forces and d(damper_state)/dt.

    ``x`` has shape (..., 4) = (z_s, v_s, z_u, v_u); ``current`` [A] must already lie in the
    damper's range (the environment clips the command). The car is the simulation core's own
    (:func:`mr_suspension_env.core.car.accelerations`, run on arrays), the damper force its
    numpy interface. Inputs are not validated here.
    """
    p = np.zeros(DAMPER)
    car.pack(p, params)
    z_s, v_s, z_u, v_u = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
    xd, vd = car.damper_motion.py_func(p, z_s, v_s, z_u, v_u)
    f_damper = damper._force(xd, vd, current, damper_state)
    body, wheel, bump, load = car.accelerations.py_func(
        p, z_s, v_s, z_u, v_u, f_damper, road_z, road_v
    )
    forces = Forces(body, wheel, f_damper, bump, load, xd, vd)
    if damper.state_size:
        rate = damper._state_derivative(xd, vd, current, damper_state)
    else:
        rate = damper_state
    return forces, rate


def linear_state_space(
    params: QuarterCarParams, damping: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Linear quarter car (A, B, C, D) for python-control, with the damper force as an input.

    States x = (d, v_s, z_u - z_r, v_u): suspension deflection, body velocity, tyre
    deflection, wheel velocity. Inputs u = (F, v_r): an extra force on the damper axis
    (> 0 resists extension; the wheel sees r F) and the road's vertical velocity. Outputs
    y = (a_s, d, z_u - z_r, N - N_0): body acceleration, deflection, tyre deflection and
    dynamic tyre load. ``damping`` [N s/m] is a linear damper on the damper axis (use 0 for
    the bare spring-mass system, e.g. when F is the whole damper force). Bump stops and tyre
    lift-off are left out.
    """
    if not (math.isfinite(damping) and damping >= 0):
        raise ValueError(f"damping must be finite and >= 0 N s/m; got {damping}")
    ms, mu = params.sprung_mass, params.unsprung_mass
    ks, kt, ct, r = (
        params.spring_stiffness,
        params.tyre_stiffness,
        params.tyre_damping,
        params.motion_ratio,
    )
    c = damping * r**2
    a = np.array(
        [
            [0.0, 1.0, 0.0, -1.0],
            [-ks / ms, -c / ms, 0.0, c / ms],
            [0.0, 0.0, 0.0, 1.0],
            [ks / mu, c / mu, -kt / mu, -(c + ct) / mu],
        ]
    )
    b = np.array([[0.0, 0.0], [-r / ms, 0.0], [0.0, -1.0], [r / mu, ct / mu]])
    cmat = np.array([a[1], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, -kt, -ct]])
    d = np.array([b[1], [0.0, 0.0], [0.0, 0.0], [0.0, ct]])
    return a, b, cmat, d
