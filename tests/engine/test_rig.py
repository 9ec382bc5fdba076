"""The test rig, the damper resolver, eq. (8) and the linear reference damper."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import mr_suspension_env
from mr_suspension_env.dampers import (
    AnfisDamper,
    LinearDamper,
    LuGreDamper,
    make_damper,
    relative_error,
    sinusoid,
)
from mr_suspension_env.engine.rig import drive
from tests.dampers.properties import cycle_work


def test_make_damper_resolves_names(anfis: AnfisDamper) -> None:
    assert isinstance(make_damper("anfis"), AnfisDamper)
    assert isinstance(make_damper("lugre"), LuGreDamper)
    linear = make_damper("linear", c_min=1000.0, c_max=None)
    assert isinstance(linear, LinearDamper) and linear.c_max == 1000.0
    assert make_damper(anfis) is anfis


def test_make_damper_refuses_unknown_names() -> None:
    with pytest.raises(ValueError, match=r"unknown damper 'bouc-wen'; choose one of \['anfis'"):
        make_damper("bouc-wen")
    with pytest.raises(TypeError):
        make_damper("linear", stiffness=3.0)
    with pytest.raises(TypeError, match="cannot apply parameters"):
        make_damper(LinearDamper(), c_min=1.0)


def test_sinusoid_is_the_paper_excitation() -> None:
    t, d, v = sinusoid(0.025, 1.5, samples_per_cycle=400)
    assert t[1] == pytest.approx(1 / 600)
    assert d.max() == pytest.approx(0.025)
    assert np.abs(v).max() == pytest.approx(0.2356, rel=1e-3)  # "235.6 mm/s" of Section 3.1
    with pytest.raises(ValueError, match="frequency > 0 Hz"):
        sinusoid(0.025, 0.0)


def test_relative_error_is_equation_8() -> None:
    assert relative_error([1.0, -2.0, 3.0], [1.5, -2.0, 2.0]) == pytest.approx(1.5 / 6.0)
    with pytest.raises(ValueError, match="all-zero"):
        relative_error([0.0, 0.0], [1.0, 1.0])


def test_linear_damper_dissipates_pi_c_omega_x2() -> None:
    """Energy per cycle of a viscous damper: W = pi c omega X^2 (closed form)."""
    damper = LinearDamper(c_min=2000.0, c_max=6000.0)
    for current, c in ((0.0, 2000.0), (0.4, 4000.0), (0.8, 6000.0)):
        work = cycle_work(damper, 0.02, 2.0, current)
        assert work == pytest.approx(math.pi * c * 2 * math.pi * 2.0 * 0.02**2, rel=1e-9)


def test_linear_defaults_are_energy_equivalent_to_the_anfis(anfis: AnfisDamper) -> None:
    """The documented defaults: c = W / (pi omega X^2) of the ANFIS 1.00 Hz, 25 mm loop."""
    linear = LinearDamper()
    for current, c in ((0.0, linear.c_min), (0.8, linear.c_max)):
        c_anfis = cycle_work(anfis, 0.025, 1.0, current) / (math.pi * 2 * math.pi * 0.025**2)
        assert c == pytest.approx(c_anfis, rel=0.01)


def test_drive_handles_batches_and_current_profiles(lugre: LuGreDamper) -> None:
    _, d, v = sinusoid(0.01, 2.0, cycles=2, samples_per_cycle=200)
    batch_d = np.stack([d, 0.5 * d], axis=1)
    batch_v = np.stack([v, 0.5 * v], axis=1)
    current = np.linspace(0, 0.8, d.size)[:, None]
    force = drive(lugre, batch_d, batch_v, current, dt=1 / 400)
    assert force.shape == (400, 2)
    single = drive(lugre, 0.5 * d, 0.5 * v, current[:, 0], dt=1 / 400)
    np.testing.assert_allclose(force[:, 1], single, rtol=1e-12)


def test_drive_refuses_bad_input(lugre: LuGreDamper) -> None:
    _, d, v = sinusoid(0.01, 2.0)
    with pytest.raises(ValueError, match="dt > 0"):
        drive(lugre, d, v, 0.4, dt=0.0)
    with pytest.raises(ValueError, match="time axis"):
        drive(lugre, 0.0, 0.0, 0.4, dt=0.01)
    with pytest.raises(ValueError, match=r"state0 must have shape \(1,\)"):
        drive(lugre, d, v, 0.4, dt=0.001, state0=np.zeros(3))
    with pytest.raises(ValueError, match="current must lie in"):
        drive(lugre, d, v, np.full(d.size, 0.81), dt=0.001)
    with pytest.raises(ValueError, match="velocity_m_s must be finite"):
        drive(lugre, d, np.full(d.size, np.nan), 0.4, dt=0.001)


def test_a_damper_parameter_file_resolves_by_its_format(tmp_path) -> None:
    data = Path(mr_suspension_env.__file__).parent / "dampers" / "data"
    anfis = make_damper(str(data / "anfis_paper.json"))
    assert isinstance(anfis, AnfisDamper)
    np.testing.assert_array_equal(
        anfis.force(0.01, 0.1, 0.4), AnfisDamper.from_paper().force(0.01, 0.1, 0.4)
    )
    assert isinstance(make_damper(str(data / "lugre_identified.json")), LuGreDamper)
    other = tmp_path / "other.json"
    other.write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="not a damper parameter file"):
        make_damper(str(other))
    with pytest.raises(ValueError, match="cannot read"):
        make_damper(str(tmp_path / "missing.json"))
