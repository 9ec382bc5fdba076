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
A mid-size SUV's front corner (``VEHICLES["suv"]``, the dataclass defaults): 450 kg sprung,
50 kg unsprung (a vehicle of about 2,000 kg), a 35 kN/m wheel rate (body mode 1.4 Hz on the
spring alone) and a 220 kN/m tyre (wheel hop near 11 Hz). These sit in the usual passenger-car
ranges: ride frequencies of 1-1.5 Hz, wheel hop of 10-12 Hz, unsprung-to-sprung mass ratio
near 0.1-0.15 (T. D. Gillespie, Fundamentals of Vehicle Dynamics, SAE 1992, ch. 5).

The motion ratio is the choice that matters for control. The paper's damper is a small
prototype (30 mm bore, 70 mm stroke) whose force at 0 A is already large: its small-signal
damping is about 9.0 kN s/m on the damper axis at 0 A and 42 kN s/m at 0.8 A (fitted to a
1 mm sine sweep in the environment, :mod:`mr_suspension_env.frequency`). The wheel sees r^2
of it. At r = 0.5 on the compact car below, the body mode's damping ratio is 0.41 at 0 A and
overdamped at 0.8 A: there is no soft state, and no semi-active law beats a constant 0 A.
Mounted at r = 0.4 on this vehicle the damper spans 0.15 at 0 A to 0.82 at 0.8 A, a real
soft-to-hard range (``python experiments/choose_vehicle.py`` measures it). A damper ratio of
0.4 is low for a production car (0.6-1 is usual, and above about 0.7 is preferred so that the
damper strokes enough; suspensiondesigner.com, "spring and damper ratio"): it is the price of
a small damper on a large car, and it keeps the damper's stroke within its 70 mm (the wheel
travels up to +-87 mm before the bump stop). On an ISO 8608 class C road at 20 m/s the damper
stays inside the ANFIS training ellipse 96 % of the time at 0 A and 99.6 % at 0.8 A, without a
bump-stop contact.

``VEHICLES["compact"]`` is a compact car's front corner (300 kg, 40 kg,
20 kN/m, 200 kN/m) with the damper at r = 0.5.

The coil current follows its command with a first-order lag of 15 ms: Koo, Goncalves and
Ahmadian measured time constants of 15.4 ms (on) and 13.9 ms (off) for an automotive MR
damper (ASME DETC2003/VIB-48435).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from mr_suspension_env.base.records import DAMPER
from mr_suspension_env.dampers.base import DamperModel, FloatArray
from mr_suspension_env.vehicle import equations as car


@dataclass(frozen=True)
class QuarterCarParams:
    """Quarter-car parameters, SI units. Validated on construction."""

    sprung_mass: float = 450.0  # kg, body share of one corner
    unsprung_mass: float = 50.0  # kg, wheel, hub, brake and half the links
    spring_stiffness: float = 35e3  # N/m, suspension spring rate at the wheel
    tyre_stiffness: float = 220e3  # N/m, vertical tyre rate
    tyre_damping: float = 0.0  # N s/m, vertical tyre damping (small; 0 keeps invariant points)
    motion_ratio: float = 0.4  # damper stroke per unit of wheel travel
    damper_stroke: float = 0.070  # m, full stroke, centred at static equilibrium
    bump_stop_stiffness: float = 1.0e6  # N/m on the damper axis, beyond half the stroke
    coil_time_constant: float = 0.015  # s, first-order lag of the coil current
    coil_resistance: float = 5.0  # Ohm, for the electrical power metric (assumed)
    #: the installed damper's force over its model's (unit-to-unit spread, wear; 1: the
    #: identified damper); domain randomisation draws it. A mismatch the controller side does
    #: not know: the Kalman filter, the inverse model and the designs use the model itself
    damper_force_scale: float = 1.0
    gravity: float = 9.81  # m/s^2

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(
                value, int | float | np.integer | np.floating
            ):
                raise TypeError(f"QuarterCarParams.{f.name} must be a number; got {value!r}")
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


#: Named vehicles (see the module docstring); ``vehicle="compact"`` in the environment.
VEHICLES: dict[str, QuarterCarParams] = {
    "suv": QuarterCarParams(),
    "compact": QuarterCarParams(
        sprung_mass=300.0,
        unsprung_mass=40.0,
        spring_stiffness=20e3,
        tyre_stiffness=200e3,
        motion_ratio=0.5,
    ),
}


def make_vehicle(vehicle: str | QuarterCarParams | None = None) -> QuarterCarParams:
    """A vehicle by name (a key of :data:`VEHICLES`), an instance, or the default (None)."""
    if vehicle is None:
        return QuarterCarParams()
    if isinstance(vehicle, QuarterCarParams):
        return vehicle
    if isinstance(vehicle, str) and vehicle in VEHICLES:
        return VEHICLES[vehicle]
    raise ValueError(
        f"unknown vehicle {vehicle!r}; give a QuarterCarParams or one of {sorted(VEHICLES)}"
    )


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
    (:func:`mr_suspension_env.vehicle.equations.accelerations`, run on arrays), the damper force its
    numpy interface. Inputs are not validated here.
    """
    p = np.zeros(DAMPER)
    car.pack(p, params)
    z_s, v_s, z_u, v_u = x[..., 0], x[..., 1], x[..., 2], x[..., 3]
    xd, vd = car.damper_motion.py_func(p, z_s, v_s, z_u, v_u)
    f_damper = params.damper_force_scale * damper._force(xd, vd, current, damper_state)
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
