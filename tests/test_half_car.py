"""The linear half car: its frequency responses (python-control) against a model written here
independently (mass, damping and stiffness matrices in absolute coordinates, solved at each
frequency), its natural frequencies against the closed form when the axles decouple, and its
decoupled front corner against the quarter car's own linear model."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from mr_suspension_env.vehicle import QuarterCarParams
from mr_suspension_env.vehicle import linear_state_space as quarter_car_model
from mr_suspension_env.vehicle.half_car import HalfCarParams, linear_state_space

FREQUENCIES = np.geomspace(0.5, 20.0, 40)  # Hz
DAMPING = (9000.0, 8000.0)  # N s/m on the damper axes


def independent_response(p: HalfCarParams, damping, frequency: float) -> np.ndarray:
    """(heave acceleration, pitch acceleration) per unit road velocity under (front, rear)
    wheel, shape (2, 2), from M q'' + C q' + K q = K_r z_r + C_r z_r' in q = (z, theta, z_uf,
    z_ur), with z_r = v_r / (j w)."""
    m, inertia = p.sprung_mass, p.pitch_inertia
    lever = [-p.front_distance, p.rear_distance]  # the body over axle i: z + lever_i theta
    mass = np.diag([m, inertia, *p.unsprung_mass])
    stiffness, damping_matrix = np.zeros((4, 4)), np.zeros((4, 4))
    road_k, road_c = np.zeros((4, 2)), np.zeros((4, 2))
    for i in range(2):
        # the suspension's deflection z + lever_i theta - z_ui as a row of q
        e = np.array([1.0, lever[i], 0.0, 0.0])
        e[2 + i] = -1.0
        stiffness += p.spring_stiffness[i] * np.outer(e, e)
        damping_matrix += damping[i] * p.motion_ratio[i] ** 2 * np.outer(e, e)
        stiffness[2 + i, 2 + i] += p.tyre_stiffness[i]
        damping_matrix[2 + i, 2 + i] += p.tyre_damping[i]
        road_k[2 + i, i], road_c[2 + i, i] = p.tyre_stiffness[i], p.tyre_damping[i]
    w = 2 * np.pi * frequency
    dynamic = -(w**2) * mass + 1j * w * damping_matrix + stiffness
    q = np.linalg.solve(dynamic, (road_k + 1j * w * road_c) / (1j * w))  # per unit road velocity
    return -(w**2) * q[:2]  # accelerations of z and theta


@pytest.mark.parametrize("params", [HalfCarParams(), HalfCarParams(
    sprung_mass=700.0, pitch_inertia=1500.0, front_distance=1.1, rear_distance=1.6,
    unsprung_mass=(40.0, 45.0), spring_stiffness=(25e3, 30e3), tyre_stiffness=(200e3, 210e3),
    tyre_damping=(100.0, 150.0), motion_ratio=(0.5, 0.45))])  # fmt: skip
def test_the_heave_and_pitch_responses_match_an_independent_model(params):
    system = control.ss(*linear_state_space(params, DAMPING))
    for f in FREQUENCIES:
        mine = system(2j * np.pi * f)[:2, 2:]  # outputs a_z, alpha; inputs v_rf, v_rr
        theirs = independent_response(params, DAMPING, f)
        np.testing.assert_allclose(mine, theirs, rtol=5e-3, atol=1e-9 * np.abs(theirs).max())


def test_with_a_dynamic_index_of_one_the_front_corner_is_a_quarter_car():
    """I = m a b: the front corner rides as the quarter car of its axle's sprung mass (its
    deflection response to the front road equals the quarter car's linear model's), and the
    front road does not move the rear corner."""
    p = HalfCarParams()
    p = dataclasses.replace(p, pitch_inertia=p.sprung_mass * p.front_distance * p.rear_distance)
    half = control.ss(*linear_state_space(p, DAMPING))
    quarter = QuarterCarParams(
        sprung_mass=p.axle_sprung_mass[0], unsprung_mass=p.unsprung_mass[0],
        spring_stiffness=p.spring_stiffness[0], tyre_stiffness=p.tyre_stiffness[0],
        motion_ratio=p.motion_ratio[0],
    )  # fmt: skip
    single = control.ss(*quarter_car_model(quarter, DAMPING[0]))
    for f in FREQUENCIES:
        s = 2j * np.pi * f
        front_deflection = half(s)[2, 2]  # output d_f, input v_rf
        assert front_deflection == pytest.approx(single(s)[1, 1], rel=1e-9)  # d from v_r
        assert abs(half(s)[3, 2]) < 1e-9 * abs(front_deflection)  # d_r from v_rf


def test_decoupled_natural_frequencies_follow_the_closed_form():
    """Undamped, with I = m a b: the eigenfrequencies are each axle's two-mass frequencies,
    the roots of m_s m_u w^4 - (m_s (k + k_t) + m_u k) w^2 + k k_t = 0."""
    p = HalfCarParams()
    p = dataclasses.replace(p, pitch_inertia=p.sprung_mass * p.front_distance * p.rear_distance)
    a, *_ = linear_state_space(p, (0.0, 0.0))
    found = np.sort(np.abs(np.linalg.eigvals(a).imag))[::2]  # each +- pair once
    expected = []
    for ms, mu, k, kt in zip(p.axle_sprung_mass, p.unsprung_mass, p.spring_stiffness,
                             p.tyre_stiffness, strict=True):  # fmt: skip
        expected += list(np.sqrt(np.roots([ms * mu, -(ms * (k + kt) + mu * k), k * kt])))
    np.testing.assert_allclose(found, np.sort(expected), rtol=1e-9)


@pytest.mark.parametrize(
    "change, error",
    [
        ({"unsprung_mass": 50.0}, TypeError),
        ({"spring_stiffness": (35e3,)}, TypeError),
        ({"sprung_mass": (900.0, 900.0)}, TypeError),
        ({"tyre_stiffness": (220e3, -1.0)}, ValueError),
        ({"front_distance": float("nan")}, ValueError),
        ({"motion_ratio": (0.4, True)}, TypeError),
    ],
)
def test_bad_half_car_parameters_are_refused(change, error):
    with pytest.raises(error, match="HalfCarParams"):
        HalfCarParams(**change)
    with pytest.raises(ValueError, match="damping"):
        linear_state_space(HalfCarParams(), (-1.0, 0.0))
