"""The half car (pitch plane): its parameters and its linear model for python-control.

Its nonlinear equations are :mod:`~mr_suspension_env.vehicle.body`'s, its environment
``MRHalfCar-v0`` (:mod:`mr_suspension_env.envs.body_car`). The linear model is
:func:`~mr_suspension_env.vehicle.corners.linear_model`'s body on two corners.

One side of the vehicle: a rigid body of mass m (half the body's) and pitch inertia I (half
the body's) on a front and a rear corner, each a quarter car's suspension (spring at the wheel,
damper at its motion ratio r, tyre) under an unsprung mass. The body's centre of gravity lies
a behind the front axle and b ahead of the rear one (wheelbase L = a + b). Coordinates follow
ISO 8855 (x forward, z up): heave z of the centre of gravity, pitch theta positive nose down,
so the body moves by z_f = z - a theta over the front axle and z_r = z + b theta over the rear;
each corner's deflection is d = z_body - z_u (positive extension), as in the quarter car.

Default vehicle: the quarter car's mid-size SUV (:mod:`mr_suspension_env.vehicle.quarter_car`),
one side of it: 900 kg of the body's 1,800 kg, the centre of gravity 1.35 m behind the front
axle on a 2.8 m wheelbase (52 % of the body on the front axle: 466 kg a front corner, where the
quarter car rounds to 450 kg), a pitch inertia of half the body's at a dynamic index
I / (m a b) of 1.1 (passenger cars lie near 1: T. D. Gillespie, Fundamentals of Vehicle
Dynamics, SAE 1992, ch. 5; 1 would decouple the axles exactly), the quarter car's wheel rate
(35 kN/m) in front and a 10 % stiffer rear (38.5 kN/m: a rear ride frequency about 10 % above
the front's, Olley's flat-ride rule in Gillespie ch. 5), its unsprung masses, tyres and the MR
damper at a motion ratio of 0.4 on both axles.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.vehicle.corners import CORNER_FIELDS, check_damping, checked, linear_model
from mr_suspension_env.vehicle.quarter_car import QuarterCarParams

#: The axles, front first, in every per-axle field and array.
AXLES = ("front", "rear")


@dataclass(frozen=True)
class HalfCarParams:
    """Half-car parameters, SI units; per-axle values are (front, rear). Validated on
    construction."""

    sprung_mass: float = 900.0  # kg, half the body
    pitch_inertia: float = 1937.9  # kg m^2, half the body's: 1.1 m a b
    front_distance: float = 1.35  # m, a: centre of gravity to the front axle
    rear_distance: float = 1.45  # m, b: centre of gravity to the rear axle
    unsprung_mass: tuple[float, float] = (50.0, 50.0)  # kg
    spring_stiffness: tuple[float, float] = (35e3, 38.5e3)  # N/m, wheel rates
    tyre_stiffness: tuple[float, float] = (220e3, 220e3)  # N/m
    tyre_damping: tuple[float, float] = (0.0, 0.0)  # N s/m
    motion_ratio: tuple[float, float] = (0.4, 0.4)  # damper stroke per unit of wheel travel
    # the damper, its coil and the bump stops: the quarter car's on every corner
    damper_stroke: float = 0.070  # m, full stroke, centred at static equilibrium
    bump_stop_stiffness: float = 1.0e6  # N/m on the damper axis, beyond half the stroke
    coil_time_constant: float = 0.015  # s, first-order lag of each coil's current
    coil_resistance: float = 5.0  # Ohm, each coil's (assumed)
    #: where ride comfort is taken: the driver's seat, this far behind the front axle (an
    #: SUV's driver hip point near the centre of gravity; assumed)
    seat_distance: float = 1.3  # m
    gravity: float = 9.81  # m/s^2

    def __post_init__(self) -> None:
        for f in fields(self):
            pair = f.type.startswith("tuple")
            zero = f.name in ("tyre_damping", "coil_time_constant", "seat_distance")
            value = checked("HalfCarParams", f.name, getattr(self, f.name), pair, zero)
            object.__setattr__(self, f.name, value)

    @property
    def wheelbase(self) -> float:
        return self.front_distance + self.rear_distance

    @property
    def dynamic_index(self) -> float:
        """I / (m a b): 1 makes the front and the rear corner independent quarter cars."""
        return self.pitch_inertia / (self.sprung_mass * self.front_distance * self.rear_distance)

    @property
    def axle_sprung_mass(self) -> tuple[float, float]:
        """The body's static share on each axle [kg]: m b / L, m a / L."""
        m, length = self.sprung_mass, self.wheelbase
        return m * self.rear_distance / length, m * self.front_distance / length

    @property
    def half_stroke(self) -> float:
        """Damper travel [m] from mid-stroke to either end."""
        return 0.5 * self.damper_stroke

    def quarter_car(self, axle: int) -> QuarterCarParams:
        """The quarter car of axle 0 (front) or 1 (rear): its static share of the body, its
        wheel, spring, tyre, damper and coil (what a corner's controller designs for; the
        corner is that quarter car exactly at a dynamic index of 1)."""
        if axle not in (0, 1):
            raise ValueError(f"axle must be 0 (front) or 1 (rear); got {axle!r}")
        return QuarterCarParams(
            sprung_mass=self.axle_sprung_mass[axle],
            unsprung_mass=self.unsprung_mass[axle],
            spring_stiffness=self.spring_stiffness[axle],
            tyre_stiffness=self.tyre_stiffness[axle],
            tyre_damping=self.tyre_damping[axle],
            motion_ratio=self.motion_ratio[axle],
            damper_stroke=self.damper_stroke,
            bump_stop_stiffness=self.bump_stop_stiffness,
            coil_time_constant=self.coil_time_constant,
            coil_resistance=self.coil_resistance,
            gravity=self.gravity,
        )

    @property
    def static_tyre_load(self) -> tuple[float, float]:
        """Each tyre's static load [N]: its axle's body share and its unsprung mass."""
        return tuple(
            (body + wheel) * self.gravity
            for body, wheel in zip(self.axle_sprung_mass, self.unsprung_mass, strict=True)
        )


def linear_state_space(
    params: HalfCarParams, damping: tuple[float, float] = (0.0, 0.0)
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Linear half car (A, B, C, D) for python-control, with the two damper forces as inputs.

    States x = (d_f, d_r, v_z, omega, z_uf - z_rf, z_ur - z_rr, v_uf, v_ur): the suspension
    deflections, the body's heave and pitch rates, the tyre deflections and the wheel
    velocities. Inputs u = (F_f, F_r, v_rf, v_rr): an extra force on each damper axis (> 0
    resists extension; the wheel sees r F) and the road's vertical velocity under each wheel.
    Outputs y = (a_z, alpha, d_f, d_r, z_uf - z_rf, z_ur - z_rr, N_f - N_0f, N_r - N_0r): heave
    and pitch accelerations at the centre of gravity, deflections, tyre deflections and dynamic
    tyre loads (:func:`~mr_suspension_env.vehicle.corners.linear_model`). ``damping``
    [N s/m] is a linear damper on each damper axis (0 for the bare spring-mass system, e.g.
    when F is the whole damper force). Bump stops and tyre lift-off are left out, as in the
    quarter car's model.
    """
    check_damping(damping, 2)
    levers = [[1.0, -params.front_distance], [1.0, params.rear_distance]]
    return linear_model([params.sprung_mass, params.pitch_inertia], levers, corners(params),
                        damping)  # fmt: skip


def corners(params) -> dict[str, FloatArray]:
    """The per-corner arrays of :func:`~mr_suspension_env.vehicle.corners.linear_model`,
    from the per-axle pairs of ``params`` (a half car's; a full car's repeat each pair for the
    left and the right corner)."""
    return {name: np.array(getattr(params, name), dtype=float) for name in CORNER_FIELDS}


__all__ = ["AXLES", "HalfCarParams", "linear_state_space"]
