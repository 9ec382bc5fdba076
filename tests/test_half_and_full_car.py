"""The linear half and full car: their frequency responses (python-control) against a model
written here independently (mass, damping and stiffness matrices in absolute coordinates,
solved at each frequency), the half car's natural frequencies against the closed form when the
axles decouple and its decoupled front corner against the quarter car's own linear model, and
the full car on a symmetric road against the half car."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from mr_suspension_env.vehicle import QuarterCarParams, full_car
from mr_suspension_env.vehicle import linear_state_space as quarter_car_model
from mr_suspension_env.vehicle.half_car import HalfCarParams, linear_state_space

FREQUENCIES = np.geomspace(0.5, 20.0, 40)  # Hz
DAMPING = (9000.0, 8000.0)  # N s/m on the damper axes


def independent_response(inertia, levers, corners, damping, coupling, frequency: float):
    """The body's accelerations per unit road velocity under each wheel, shape (k, n), from
    M q'' + C q' + K q = K_r z_r + C_r z_r' in the absolute coordinates q = (the body's k, the
    n wheels' heights), with z_r = v_r / (j w): the energies of the springs, dampers, tyres
    and bars written out corner by corner."""
    levers = np.asarray(levers, dtype=float)
    n, k = levers.shape
    mass = np.diag([*inertia, *corners["unsprung_mass"]])
    size = k + n
    stiffness, damping_matrix = np.zeros((size, size)), np.zeros((size, size))
    road_k, road_c = np.zeros((size, n)), np.zeros((size, n))
    deflection = np.zeros((n, size))  # corner i's deflection: levers_i . body - z_ui
    deflection[:, :k] = levers
    deflection[:, k:] = -np.eye(n)
    for i in range(n):
        e = deflection[i]
        stiffness += corners["spring_stiffness"][i] * np.outer(e, e)
        damping_matrix += damping[i] * corners["motion_ratio"][i] ** 2 * np.outer(e, e)
        stiffness[k + i, k + i] += corners["tyre_stiffness"][i]
        damping_matrix[k + i, k + i] += corners["tyre_damping"][i]
        road_k[k + i, i], road_c[k + i, i] = (
            corners["tyre_stiffness"][i],
            corners["tyre_damping"][i],
        )
    for i in range(n):
        for j in range(n):
            stiffness += coupling[i][j] * np.outer(deflection[i], deflection[j])
    w = 2 * np.pi * frequency
    dynamic = -(w**2) * mass + 1j * w * damping_matrix + stiffness
    q = np.linalg.solve(dynamic, (road_k + 1j * w * road_c) / (1j * w))
    return -(w**2) * q[:k]


def half_car_terms(p: HalfCarParams):
    levers = [[1.0, -p.front_distance], [1.0, p.rear_distance]]
    fields = ("unsprung_mass", "spring_stiffness", "tyre_stiffness", "tyre_damping", "motion_ratio")
    return [p.sprung_mass, p.pitch_inertia], levers, {f: getattr(p, f) for f in fields}


@pytest.mark.parametrize("params", [HalfCarParams(), HalfCarParams(
    sprung_mass=700.0, pitch_inertia=1500.0, front_distance=1.1, rear_distance=1.6,
    unsprung_mass=(40.0, 45.0), spring_stiffness=(25e3, 30e3), tyre_stiffness=(200e3, 210e3),
    tyre_damping=(100.0, 150.0), motion_ratio=(0.5, 0.45))])  # fmt: skip
def test_the_heave_and_pitch_responses_match_an_independent_model(params):
    system = control.ss(*linear_state_space(params, DAMPING))
    inertia, levers, corners = half_car_terms(params)
    for f in FREQUENCIES:
        mine = system(2j * np.pi * f)[:2, 2:]  # outputs a_z, alpha; inputs v_rf, v_rr
        theirs = independent_response(inertia, levers, corners, DAMPING, np.zeros((2, 2)), f)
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


FULL_DAMPING = (9000.0, 9500.0, 8000.0, 8500.0)


@pytest.mark.parametrize("bars", [(0.0, 0.0), (20e3, 8e3)])
def test_the_full_cars_heave_pitch_and_roll_responses_match_an_independent_model(bars):
    """Heave, pitch and roll accelerations per unit road velocity under each of the four
    wheels, with and without anti-roll bars, on an asymmetric car (other tracks front and
    rear)."""
    params = full_car.FullCarParams(track=(1.62, 1.58), anti_roll_bar=bars)
    system = control.ss(*full_car.linear_state_space(params, FULL_DAMPING))
    axles = params.axles
    a, b = axles.front_distance, axles.rear_distance
    (tf, tr), (bf, br) = params.track, params.anti_roll_bar
    levers = [[1.0, -a, tf / 2], [1.0, -a, -tf / 2], [1.0, b, tr / 2], [1.0, b, -tr / 2]]
    _, _, axle = half_car_terms(axles)
    corners = {name: np.repeat(values, 2) for name, values in axle.items()}
    coupling = np.zeros((4, 4))
    for left, k_bar in ((0, bf), (2, br)):
        coupling[left : left + 2, left : left + 2] = k_bar * np.array([[1, -1], [-1, 1]])
    inertia = [params.sprung_mass, params.pitch_inertia, params.roll_inertia]
    for f in FREQUENCIES:
        mine = system(2j * np.pi * f)[:3, 4:]  # body accelerations from the road velocities
        theirs = independent_response(inertia, levers, corners, FULL_DAMPING, coupling, f)
        np.testing.assert_allclose(mine, theirs, rtol=5e-3, atol=1e-9 * np.abs(theirs).max())


def test_a_symmetric_road_gives_no_roll_and_the_half_cars_heave_and_pitch():
    """The same road under the left and the right wheels of a car with identical sides (and
    bars): no roll, and the heave and pitch responses of the half car of its axles."""
    params = full_car.FullCarParams(anti_roll_bar=(20e3, 8e3))
    full = control.ss(*full_car.linear_state_space(params, (9000.0, 9000.0, 8000.0, 8000.0)))
    half = control.ss(*linear_state_space(params.axles, (9000.0, 8000.0)))
    for f in FREQUENCIES:
        s = 2j * np.pi * f
        front, rear = full(s)[:3, 4] + full(s)[:3, 5], full(s)[:3, 6] + full(s)[:3, 7]
        for both, half_input in ((front, half(s)[:2, 2]), (rear, half(s)[:2, 3])):
            assert abs(both[2]) < 1e-9 * abs(both[0])  # roll
            np.testing.assert_allclose(both[:2], half_input, rtol=1e-9)


def test_bad_full_car_parameters_are_refused():
    with pytest.raises(TypeError, match=r"FullCarParams\.axles"):
        full_car.FullCarParams(axles=None)
    with pytest.raises(TypeError, match=r"FullCarParams\.track"):
        full_car.FullCarParams(track=1.6)
    with pytest.raises(ValueError, match=r"FullCarParams\.anti_roll_bar"):
        full_car.FullCarParams(anti_roll_bar=(-1.0, 0.0))
    with pytest.raises(ValueError, match="damping"):
        full_car.linear_state_space(full_car.FullCarParams(), (1.0, 2.0))
