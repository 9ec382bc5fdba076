"""Vehicle parameters and the linear model."""

from __future__ import annotations

import numpy as np
import pytest

from mr_suspension_env.dampers import LinearDamper
from mr_suspension_env.vehicle import QuarterCarParams, evaluate, linear_state_space


def test_parameters_are_validated() -> None:
    with pytest.raises(ValueError, match="sprung_mass must be finite and > 0"):
        QuarterCarParams(sprung_mass=-1.0)
    with pytest.raises(ValueError, match="tyre_damping must be finite and >= 0"):
        QuarterCarParams(tyre_damping=float("nan"))
    with pytest.raises(TypeError, match="sprung_mass must be a number; got 'heavy'"):
        QuarterCarParams(sprung_mass="heavy")
    with pytest.raises(TypeError, match="motion_ratio must be a number; got True"):
        QuarterCarParams(motion_ratio=True)
    assert QuarterCarParams().static_tyre_load == pytest.approx(500 * 9.81)


def test_undamped_linear_model_has_the_two_dof_natural_frequencies() -> None:
    """m_s m_u w^4 - (m_s (k_s + k_t) + m_u k_s) w^2 + k_s k_t = 0 (closed form)."""
    p = QuarterCarParams()
    a, *_ = linear_state_space(p, damping=0.0)
    ms, mu, ks, kt = p.sprung_mass, p.unsprung_mass, p.spring_stiffness, p.tyre_stiffness
    w2 = np.roots([ms * mu, -(ms * (ks + kt) + mu * ks), ks * kt])
    expected = np.sort(np.sqrt(w2))
    assert np.sort(np.abs(np.linalg.eigvals(a).imag))[::2] == pytest.approx(expected, rel=1e-9)


def test_equations_of_motion_at_equilibrium_and_off_it() -> None:
    p = QuarterCarParams()
    damper = LinearDamper(c_min=4000.0, c_max=None)
    zero = np.zeros(1)
    forces, _ = evaluate(p, damper, np.zeros((1, 4)), damper.initial_state((1,)), zero, zero, zero)
    assert forces.body_acceleration[0] == 0.0 and forces.wheel_acceleration[0] == 0.0
    assert forces.tyre_load[0] == pytest.approx(p.static_tyre_load)
    # Body 10 mm up moving up at 0.2 m/s, wheel at rest: hand-written Newton's law.
    x = np.array([[0.01, 0.2, 0.0, 0.0]])
    forces, _ = evaluate(p, damper, x, damper.initial_state((1,)), zero, zero, zero)
    r = p.motion_ratio
    suspension = p.spring_stiffness * 0.01 + r * 4000.0 * r * 0.2
    assert forces.body_acceleration[0] == pytest.approx(-suspension / p.sprung_mass)
    assert forces.wheel_acceleration[0] == pytest.approx(suspension / p.unsprung_mass)


def test_tyre_cannot_pull_and_bump_stop_engages() -> None:
    p = QuarterCarParams()
    damper = LinearDamper(c_min=0.0, c_max=None)
    zero = np.zeros(1)
    # Wheel 5 cm above the road: the tyre would pull with 10 kN; it carries no load instead.
    lifted = np.array([[0.05, 0.0, 0.05, 0.0]])
    forces, _ = evaluate(p, damper, lifted, damper.initial_state((1,)), zero, zero, zero)
    assert forces.tyre_load[0] == 0.0
    # the spring still pushes the wheel down with the body's weight: -(m_s + m_u) g / m_u
    assert forces.wheel_acceleration[0] == pytest.approx(-p.static_tyre_load / p.unsprung_mass)
    # Deflection of 100 mm at r = 0.4: the damper is 5 mm into its 35 mm half-stroke's stop.
    assert p.motion_ratio == 0.4
    rebound = np.array([[0.1, 0.0, 0.0, 0.0]])
    forces, _ = evaluate(p, damper, rebound, damper.initial_state((1,)), zero, zero, zero)
    assert forces.bump_stop_force[0] == pytest.approx(p.bump_stop_stiffness * 0.005)
