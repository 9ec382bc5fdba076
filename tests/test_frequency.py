"""Frequency responses in the environment, and the default vehicle's soft-to-hard range."""

from __future__ import annotations

import numpy as np
import pytest

from mr_suspension_env.dampers import LinearDamper
from mr_suspension_env.frequency import body_mode_damping, linear_transmissibility, sine_response
from mr_suspension_env.vehicle import QuarterCarParams, linear_state_space

control = pytest.importorskip("control")
SWEEP = np.geomspace(0.6, 3.0, 9)


def test_a_linear_damper_is_measured_as_itself() -> None:
    vehicle = QuarterCarParams()
    damper = LinearDamper(c_min=6000.0, c_max=None)
    gain = sine_response(SWEEP, 0.0, damper=damper, vehicle=vehicle)
    np.testing.assert_allclose(np.abs(gain), linear_transmissibility(vehicle, 6000.0, SWEEP),
                               rtol=0.01)  # fmt: skip
    fit = body_mode_damping(vehicle, SWEEP, gain)
    assert fit.damping == pytest.approx(6000.0, rel=0.01)
    a = linear_state_space(vehicle, 6000.0)[0]
    wn, zeta, _ = control.damp(control.ss(a, np.zeros((4, 1)), np.eye(4), 0), doprint=False)
    assert fit.damping_ratio == pytest.approx(zeta[np.argmin(wn)], rel=0.01)


def test_the_default_vehicle_gives_the_damper_a_soft_to_hard_range() -> None:
    vehicle = QuarterCarParams()
    zeta = [
        body_mode_damping(vehicle, SWEEP, sine_response(SWEEP, current)).damping_ratio
        for current in (0.0, 0.8)
    ]
    assert zeta[0] <= 0.25  # the default vehicle: soft at 0 A
    assert zeta[1] >= 0.5  # and hard
