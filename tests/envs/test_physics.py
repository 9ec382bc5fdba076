"""Physics of the environment against independent answers."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mr_suspension_env  # noqa: F401
from mr_suspension_env.dampers import LinearDamper
from mr_suspension_env.roads import FlatRoad, SineRoad
from mr_suspension_env.vehicle import QuarterCarParams, linear_state_space

control = pytest.importorskip("control")
PARAMS = QuarterCarParams()


def steady_amplitudes(
    damper,
    frequency: float,
    amplitude: float = 0.005,
    settle: float = 4.0,
    cycles: int = 10,
    params: QuarterCarParams = PARAMS,
    current: float = 0.0,
) -> tuple[float, float]:
    """Steady-state amplitudes of body acceleration and deflection under a sine road.

    Runs the environment, then fits a + b sin + c cos at the road frequency to the last
    ``cycles`` periods of the per-step info samples.
    """
    period = 1 / frequency
    length = settle + cycles * period
    env = gym.make(
        "MRQuarterCar-v0",
        damper=damper,
        road=SineRoad(amplitude, frequency),
        vehicle=params,
        episode_length=math.ceil(length / 0.01) * 0.01,
        control_period=0.01,
        action_mode="physical",
    )
    env.reset(seed=0)
    t, acc, defl = [], [], []
    truncated = False
    while not truncated:
        *_, truncated, info = env.step(np.array([current]))
        t.append(info["time"])
        acc.append(info["body_acceleration"])
        defl.append(info["suspension_deflection"])
    t = np.array(t)
    keep = t > t[-1] - cycles * period
    w = 2 * math.pi * frequency
    basis = np.stack([np.ones(keep.sum()), np.sin(w * t[keep]), np.cos(w * t[keep])], 1)
    out = []
    for y in (np.array(acc)[keep], np.array(defl)[keep]):
        coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
        out.append(math.hypot(coef[1], coef[2]))
    return out[0], out[1]


@pytest.mark.parametrize("frequency", [0.8, 1.5, 4.0, 9.0, 14.0])
def test_linear_damper_matches_python_control_frequency_response(frequency: float) -> None:
    damping, amplitude = 6000.0, 0.005
    sys = control.ss(*linear_state_space(PARAMS, damping))
    w = 2 * math.pi * frequency
    response = sys(1j * w)  # outputs (a_s, d, ...) x inputs (F, v_r)
    expected_acc = amplitude * w * abs(response[0, 1])  # z_r = A sin: v_r amplitude A w
    expected_defl = amplitude * w * abs(response[1, 1])
    acc, defl = steady_amplitudes(LinearDamper(damping, None), frequency, amplitude)
    assert acc == pytest.approx(expected_acc, rel=0.01)
    assert defl == pytest.approx(expected_defl, rel=0.01)


@pytest.mark.parametrize("damping", [1000.0, 8000.0, 30000.0])
def test_invariant_points_hold_for_any_damping(damping: float) -> None:
    """True for any force between the masses (a property of the two-mass model).

    At w = sqrt(k_t/m_u), |a_s / z_r| = k_t/m_s; at sqrt(k_t/(m_s+m_u)), |d/z_r| = (m_s+m_u)/m_s.
    """
    amplitude = 0.002
    f1 = math.sqrt(PARAMS.tyre_stiffness / PARAMS.unsprung_mass) / (2 * math.pi)
    acc, _ = steady_amplitudes(LinearDamper(damping, None), f1, amplitude, settle=3.0)
    assert acc / amplitude == pytest.approx(PARAMS.tyre_stiffness / PARAMS.sprung_mass, rel=0.01)
    total = PARAMS.sprung_mass + PARAMS.unsprung_mass
    f2 = math.sqrt(PARAMS.tyre_stiffness / total) / (2 * math.pi)
    _, defl = steady_amplitudes(LinearDamper(damping, None), f2, amplitude, settle=6.0)
    assert defl / amplitude == pytest.approx(total / PARAMS.sprung_mass, rel=0.01)


@pytest.mark.parametrize("damper", ["anfis", "lugre", "linear"])
@pytest.mark.parametrize("current", [0.0, 0.4, 0.8])
def test_car_at_rest_on_a_flat_road_stays_at_rest(damper: str, current: float) -> None:
    env = gym.make(
        "MRQuarterCar-v0",
        damper=damper,
        road=FlatRoad(),
        action_mode="physical",
        observation="full",
        episode_length=2.0,
    )
    env.reset(seed=0)
    truncated = False
    while not truncated:
        obs, reward, _, truncated, info = env.step(np.array([current], dtype=np.float32))
        assert np.all(obs[:4] == 0.0) and info["damper_force"] == 0.0
    assert info["current"] == pytest.approx(current, rel=1e-7)  # float32 action
    assert reward == 0.0  # no acceleration, deflection or tyre-load change; energy weight 0


def test_random_road_response_matches_the_spectral_integral() -> None:
    """Linear damper on class C at 20 m/s: pooled RMS of 8 runs of 20 s against
    sqrt(integral |H(f)|^2 G_vr(f) df) from python-control, G_vr the road velocity PSD."""
    from mr_suspension_env.roads import ISO8608Road

    damping, n_cars = 8330.0, 8
    vec = gym.make_vec(
        "MRQuarterCar-v0",
        num_envs=n_cars,
        vectorization_mode="vector_entry_point",
        damper=LinearDamper(damping, None),
    )
    vec.reset(seed=100)
    truncated = np.zeros(n_cars, dtype=bool)
    while not truncated.all():
        *_, truncated, info = vec.step(np.zeros((n_cars, 1), dtype=np.float32))
    metrics = info["episode_metrics"]
    simulated_acc = np.sqrt(np.mean(metrics["body_acceleration_rms"] ** 2))
    simulated_tyre = np.sqrt(np.mean(metrics["dynamic_tyre_load_rms"] ** 2))
    road, speed = ISO8608Road("C", 20.0), 20.0
    sys = control.ss(*linear_state_space(PARAMS, damping))
    f = np.geomspace(0.01 * road.n_min * speed, 10 * road.n_max * speed, 8000)  # the PSD's tails
    response = control.frequency_response(sys, 2 * math.pi * f).magnitude  # (outputs, inputs, f)
    g_vr = (2 * math.pi * f) ** 2 * road.psd(f / speed) / speed  # m^2/s^2 per Hz
    acc = math.sqrt(np.trapezoid(response[0, 1] ** 2 * g_vr, f))
    tyre = math.sqrt(np.trapezoid(response[3, 1] ** 2 * g_vr, f)) / PARAMS.static_tyre_load
    assert simulated_acc == pytest.approx(acc, rel=0.05)
    assert simulated_tyre == pytest.approx(tyre, rel=0.05)
