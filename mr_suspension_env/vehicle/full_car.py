"""The full car (heave, pitch, roll, four corners): its parameters and its linear model.

Its nonlinear equations are :mod:`~mr_suspension_env.vehicle.body`'s, its environment
``MRFullCar-v0`` (:mod:`mr_suspension_env.envs.body_car`).

The whole body: mass m, pitch inertia I_y, roll inertia I_x, on four corners (front left,
front right, rear left, rear right: :data:`CORNERS`), each a quarter car's suspension. ISO 8855
coordinates (x forward, y left, z up): heave z of the centre of gravity, pitch theta positive
nose down, roll phi positive left side up, so the body moves by z - x_i theta + y_i phi over
corner i (x_i = a in front, -b at the rear; y_i = +-track / 2). An anti-roll bar per axle adds
k_bar (d_left - d_right) to the left corner's suspension force and its opposite to the right's.

Default vehicle: the half car's SUV on both sides (:class:`~.half_car.HalfCarParams`: the body
twice its mass and pitch inertia), 1.6 m tracks front and rear and a roll inertia of 700 kg m^2
(about a fifth of the pitch inertia of 3,876 kg m^2, assumed within the ranges of passenger cars
and SUVs of this size: Gillespie, Fundamentals of Vehicle Dynamics, SAE 1992, ch. 5), no anti-roll
bars (the bars' rates are options: 0 keeps the left and the right side apart under a
symmetric road).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.vehicle.corners import check_damping, checked, linear_model
from mr_suspension_env.vehicle.half_car import HalfCarParams
from mr_suspension_env.vehicle.half_car import corners as axle_corners

#: The corners, in every per-corner array: front left, front right, rear left, rear right.
CORNERS = ("front_left", "front_right", "rear_left", "rear_right")


@dataclass(frozen=True)
class FullCarParams:
    """Full-car parameters, SI units: the per-axle values of a half car (``axles``: its body
    is half of this one's), the tracks, the roll inertia and the anti-roll bars."""

    axles: HalfCarParams = field(default_factory=HalfCarParams)
    roll_inertia: float = 700.0  # kg m^2
    track: tuple[float, float] = (1.6, 1.6)  # m, front and rear
    anti_roll_bar: tuple[float, float] = (0.0, 0.0)  # N/m at the wheels, front and rear
    #: the driver's seat this far left of the centre line (``axles.seat_distance`` behind the
    #: front axle; a left-hand-drive car's driver, half a 0.74 m seat spacing: assumed;
    #: negative on the right)
    seat_lateral: float = 0.37  # m

    def __post_init__(self) -> None:
        if not isinstance(self.axles, HalfCarParams):
            raise TypeError(f"FullCarParams.axles must be a HalfCarParams; got {self.axles!r}")
        for name, pair, allow_zero in (("roll_inertia", False, False), ("track", True, False),
                                       ("anti_roll_bar", True, True)):  # fmt: skip
            value = checked("FullCarParams", name, getattr(self, name), pair, allow_zero)
            object.__setattr__(self, name, value)
        side = self.seat_lateral  # either side of the centre line: its size is checked
        size = abs(side) if isinstance(side, int | float) and not isinstance(side, bool) else side
        checked("FullCarParams", "seat_lateral", size, False, True)

    @property
    def sprung_mass(self) -> float:
        return 2.0 * self.axles.sprung_mass

    @property
    def pitch_inertia(self) -> float:
        return 2.0 * self.axles.pitch_inertia


def linear_state_space(
    params: FullCarParams, damping: tuple[float, float, float, float] = (0.0,) * 4
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Linear full car (A, B, C, D) for python-control, the four damper forces as inputs.

    States x = (d_1..d_4, v_z, omega_pitch, omega_roll, z_u - z_r of each corner, v_u of each
    corner); inputs u = (F_1..F_4, v_r1..v_r4); outputs y = (heave, pitch and roll
    accelerations, the deflections, the tyre deflections, the dynamic tyre loads), the corners
    in the order of :data:`CORNERS` (:func:`~mr_suspension_env.vehicle.corners.linear_model`).
    ``damping`` [N s/m]: a linear damper on each damper axis.
    """
    check_damping(damping, 4)
    axles = params.axles
    a, b = axles.front_distance, axles.rear_distance
    (tf, tr), (bar_f, bar_r) = params.track, params.anti_roll_bar
    levers = [[1.0, -a, tf / 2], [1.0, -a, -tf / 2], [1.0, b, tr / 2], [1.0, b, -tr / 2]]
    per_axle = axle_corners(axles)
    corners = {name: np.repeat(values, 2) for name, values in per_axle.items()}
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    coupling = np.zeros((4, 4))
    coupling[:2, :2], coupling[2:, 2:] = bar_f * bar, bar_r * bar
    inertia = [params.sprung_mass, params.pitch_inertia, params.roll_inertia]
    return linear_model(inertia, levers, corners, damping, coupling)


__all__ = ["CORNERS", "FullCarParams", "linear_state_space"]
