"""The half and the full car's nonlinear equations of motion: a rigid body on its corners.

The one definition the half and the full car's environments run (compiled into the kernels),
the nonlinear form of :func:`mr_suspension_env.vehicle.corners.linear_model`: the body has
three coordinates q = (z, theta, phi), heave of the centre of gravity, pitch (positive nose
down) and roll (positive left side up), ISO 8855 axes (x forward, y left, z up); corner c sits
at (x_c, y_c) and the body moves there by z - x_c theta + y_c phi (its *levers* (1, -x_c,
y_c)). The half car is the same body with its roll locked (an inverse roll inertia of 0) on
two corners. Each corner is the quarter car's suspension (:mod:`.equations`), with the
wheel's height z_u and velocity:

    d_c = (levers_c . q) - z_u,c                                   (deflection, > 0 extension)
    S_c = -(k_c d_c + k_bar,c (d_c - d_partner) + r_c (F_c + F_bs,c))  (on the body, upwards)
    m a_z = sum S_c,   I_y alpha_theta = sum (-x_c) S_c,   I_x alpha_phi = sum y_c S_c
    m_u,c a_u,c = -S_c - T_c,   T_c = min(k_t (z_u - z_r) + c_t (v_u - v_r), N_0,c)

F_c is the damper's force on its axis (> 0 resists extension) at r_c d_c, r_c dd_c/dt; F_bs
the bump stop beyond half the stroke; N_0,c the corner's static tyre load (its share of the
body's weight and its wheel's), so that the states are measured from static equilibrium and
the tyre load N_0 - T never goes negative. An anti-roll bar couples the two corners of an axle
(its partner). The body's angles are small: the levers are not rotated.

The functions work on rows of arrays with offsets (the kernels' state and work rows); the
state of a car is the 14 values of :data:`X`: the 7 coordinates (the body's 3, then each
corner's wheel height) and their 7 rates.
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import offsets
from mr_suspension_env.vehicle.full_car import FullCarParams
from mr_suspension_env.vehicle.half_car import HalfCarParams

#: The most corners a body stands on.
MAX_CORNERS = 4
#: The body's coordinates (heave, pitch, roll), then the wheels' heights.
BODY_DOF = 3
COORDINATES = BODY_DOF + MAX_CORNERS

#: A car's state: the coordinates (:data:`Q`) and their rates.
X, X_SIZE = offsets("BodyCarState", ("q", COORDINATES), ("dq", COORDINATES))
#: The coordinates (and their rates, and accelerations) in order: the body's, then the wheels'.
Q, _ = offsets("Coordinates", ("heave", 1), ("pitch", 1), ("roll", 1), ("wheel", MAX_CORNERS))
#: A wheel's road input, and the loads :func:`accelerations` gives a corner.
ROAD, ROAD_SIZE = offsets("WheelRoad", ("elevation", 1), ("velocity", 1))
LOAD, LOAD_SIZE = offsets("CornerLoads", ("bump_stop", 1), ("tyre", 1))

#: One corner's parameters in the vehicle block.
CORNER, CORNER_SIZE = offsets(
    "Corner",
    ("lever", BODY_DOF),  # 1, -x_c, y_c: the body's motion here per coordinate
    ("inv_unsprung_mass", 1),  # 1/kg
    ("spring_stiffness", 1),  # N/m at the wheel
    ("tyre_stiffness", 1),  # N/m
    ("tyre_damping", 1),  # N s/m
    ("motion_ratio", 1),
    ("half_stroke", 1),  # m on the damper axis
    ("bump_stop_stiffness", 1),  # N/m on the damper axis
    ("static_load", 1),  # N, the static tyre load N_0
    ("bar_stiffness", 1),  # N/m at the wheel: the anti-roll bar to the partner corner
    ("partner", 1),  # the other corner of the axle
    ("track", 1),  # the wheel track the corner runs on: 0 left, 1 right
    ("behind", 1),  # m: how far the wheel runs behind the front axle (its road is delayed)
)

#: The vehicle block: the number of corners, the body's inverse inertias (0 locks a
#: coordinate), the seat's levers and the corners.
BODY, BODY_SIZE = offsets(
    "BodyCar",
    ("corners", 1),
    ("inv_inertia", BODY_DOF),  # 1/kg, 1/(kg m^2), 1/(kg m^2): heave, pitch, roll
    ("seat", BODY_DOF),  # the seat's levers (1, -x_seat, y_seat)
    ("corner", MAX_CORNERS * CORNER_SIZE),
)


@jit
def corner(c):
    """Where corner c's parameters start in the vehicle block."""
    return BODY.corner + c * CORNER_SIZE


def pack(vehicle) -> np.ndarray:
    """The vehicle block of a :class:`~mr_suspension_env.vehicle.half_car.HalfCarParams` (two
    corners: front, rear) or a :class:`~mr_suspension_env.vehicle.full_car.FullCarParams`
    (four: :data:`~mr_suspension_env.vehicle.full_car.CORNERS`)."""
    b = np.zeros(BODY_SIZE)
    if isinstance(vehicle, HalfCarParams):
        axles, full = vehicle, False
        b[BODY.inv_inertia : BODY.inv_inertia + 3] = (1 / axles.sprung_mass,
                                                      1 / axles.pitch_inertia, 0.0)  # fmt: skip
        # (x, y, track, partner) of each corner; a half car's wheels run on the left track
        places = [(axles.front_distance, 0.0, 0, 0), (-axles.rear_distance, 0.0, 0, 1)]
        bars = (0.0, 0.0)
        seat_y = 0.0
    elif isinstance(vehicle, FullCarParams):
        axles, full = vehicle.axles, True
        b[BODY.inv_inertia : BODY.inv_inertia + 3] = (
            1 / vehicle.sprung_mass, 1 / vehicle.pitch_inertia, 1 / vehicle.roll_inertia
        )  # fmt: skip
        (tf, tr), (bars_f, bars_r) = vehicle.track, vehicle.anti_roll_bar
        a, r = axles.front_distance, axles.rear_distance
        places = [(a, tf / 2, 0, 1), (a, -tf / 2, 1, 0), (-r, tr / 2, 0, 3), (-r, -tr / 2, 1, 2)]
        bars = (bars_f, bars_r)
        seat_y = vehicle.seat_lateral
    else:
        raise TypeError(f"expected a HalfCarParams or a FullCarParams; got {vehicle!r}")
    b[BODY.corners] = len(places)
    b[BODY.seat : BODY.seat + 3] = (1.0, -(axles.front_distance - axles.seat_distance), seat_y)
    loads = axles.static_tyre_load
    for c, (x, y, track, partner) in enumerate(places):
        axle = c // 2 if full else c
        k = corner(c)
        b[k + CORNER.lever : k + CORNER.lever + 3] = (1.0, -x, y)
        b[k + CORNER.inv_unsprung_mass] = 1 / axles.unsprung_mass[axle]
        b[k + CORNER.spring_stiffness] = axles.spring_stiffness[axle]
        b[k + CORNER.tyre_stiffness] = axles.tyre_stiffness[axle]
        b[k + CORNER.tyre_damping] = axles.tyre_damping[axle]
        b[k + CORNER.motion_ratio] = axles.motion_ratio[axle]
        b[k + CORNER.half_stroke] = axles.half_stroke
        b[k + CORNER.bump_stop_stiffness] = axles.bump_stop_stiffness
        b[k + CORNER.static_load] = loads[axle]
        b[k + CORNER.bar_stiffness] = bars[axle]
        b[k + CORNER.partner] = partner
        b[k + CORNER.track] = track
        b[k + CORNER.behind] = axles.front_distance - x
    return b


@jit
def lever_sum(b, at, x, xo):
    """sum_j b[at + j] x[xo + j] over the body's coordinates: the body's motion at the point
    whose levers start at b[at]."""
    return b[at] * x[xo] + b[at + 1] * x[xo + 1] + b[at + 2] * x[xo + 2]


@jit
def deflection(b, c, x, xo):
    """(deflection [m], its rate [m/s]) of corner c at the state x[xo:]."""
    k = corner(c) + CORNER.lever
    d = lever_sum(b, k, x, xo + X.q) - x[xo + X.q + Q.wheel + c]
    rate = lever_sum(b, k, x, xo + X.dq) - x[xo + X.dq + Q.wheel + c]
    return d, rate


@jit
def damper_motion(b, c, x, xo):
    """(displacement [m], velocity [m/s]) on corner c's damper axis at the state x[xo:]."""
    d, rate = deflection(b, c, x, xo)
    r = b[corner(c) + CORNER.motion_ratio]
    return r * d, r * rate


@jit
def accelerations(b, x, xo, force, fo, road, ro, acc, ao, loads, lo):
    """The car's accelerations at the state x[xo:], written to acc[ao:ao + 7] (the coordinates
    of :data:`Q`), with corner c's damper force [N, damper axis] at force[fo + c] and its
    road's input (:data:`ROAD`) at road[ro + c ROAD_SIZE:]; each corner's loads (:data:`LOAD`:
    bump-stop force [N, damper axis], tyre load [N]) to loads[lo + c LOAD_SIZE:]."""
    corners = int(b[BODY.corners])
    for j in range(BODY_DOF):
        acc[ao + j] = 0.0
    for c in range(corners):
        k = corner(c)
        d, _ = deflection(b, c, x, xo)
        partner = int(b[k + CORNER.partner])
        d_partner, _ = deflection(b, partner, x, xo)
        r = b[k + CORNER.motion_ratio]
        over = abs(r * d) - b[k + CORNER.half_stroke]
        bump = b[k + CORNER.bump_stop_stiffness] * np.sign(r * d) * max(over, 0.0)
        suspension = (
            b[k + CORNER.spring_stiffness] * d
            + b[k + CORNER.bar_stiffness] * (d - d_partner)
            + r * (force[fo + c] + bump)
        )
        wheel, w = Q.wheel + c, ro + c * ROAD_SIZE
        tyre = b[k + CORNER.tyre_stiffness] * (x[xo + X.q + wheel] - road[w + ROAD.elevation])
        tyre += b[k + CORNER.tyre_damping] * (x[xo + X.dq + wheel] - road[w + ROAD.velocity])
        tyre = min(tyre, b[k + CORNER.static_load])
        for j in range(BODY_DOF):
            acc[ao + j] -= b[k + CORNER.lever + j] * suspension
        acc[ao + wheel] = (suspension - tyre) * b[k + CORNER.inv_unsprung_mass]
        loads[lo + c * LOAD_SIZE + LOAD.bump_stop] = bump
        loads[lo + c * LOAD_SIZE + LOAD.tyre] = b[k + CORNER.static_load] - tyre
    for j in range(BODY_DOF):
        acc[ao + j] *= b[BODY.inv_inertia + j]
    for c in range(corners, MAX_CORNERS):
        acc[ao + Q.wheel + c] = 0.0
