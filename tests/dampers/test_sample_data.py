"""The shipped sample of damper test data: the paper's published network with the stated
noise, and ``mr-suspension fit-anfis sample`` trains on it as documented."""

from __future__ import annotations

import numpy as np
import pytest

from mr_suspension_env.cli import main
from mr_suspension_env.dampers import AnfisDamper
from mr_suspension_env.dampers.anfis_data import SAMPLE_DATA, read_test_data


def test_the_sample_is_the_published_network_with_its_stated_noise():
    data = read_test_data(str(SAMPLE_DATA))
    assert data.time.size == 4500 and np.unique(data.record).size == 45
    damper = AnfisDamper.from_paper()  # the data in mm, mm/s and kN; the model in SI units

    def force(d_mm, v_mm_s):  # N
        return damper.force(1e-3 * d_mm, 1e-3 * v_mm_s, data.current)

    d, v = data.displacement, data.velocity
    residual = 1e3 * data.force - force(d, v)
    # the 10 N on the force, and what the noise of the recorded inputs (0.02 mm, 0.2 mm/s)
    # moves the model's force at them, from its slopes (central differences)
    slope_d = (force(d + 1e-3, v) - force(d - 1e-3, v)) / 2e-3
    slope_v = (force(d, v + 1e-2) - force(d, v - 1e-2)) / 2e-2
    expected = np.sqrt(10.0**2 + np.mean((0.02 * slope_d) ** 2 + (0.2 * slope_v) ** 2))
    assert abs(residual.mean()) < 1.0
    assert residual.std() == pytest.approx(expected, rel=0.05)


def test_fit_anfis_trains_on_the_sample(tmp_path):
    pytest.importorskip("torch")
    out = tmp_path / "fitted.json"
    assert main(["fit-anfis", "sample", "--out", str(out), "--epochs", "3", "--quiet"]) == 0
    fitted = AnfisDamper.from_file(out)
    assert fitted.current_range == (0.0, 0.8)


def test_a_data_set_must_span_the_coil_range_before_training():
    """A rig's 0.7999 A stands for the coil's 0.8 A; data up to 0.5 A only are refused before
    any training (make_damper would refuse the file it made)."""
    from mr_suspension_env.dampers.anfis_data import DamperDataError, coil_range

    assert coil_range(0.0004, 0.7999) == [0.0, 0.8]
    assert coil_range(0.0, 0.5) == [0.0, 0.5]
    pytest.importorskip("torch")
    from mr_suspension_env.dampers.anfis_training import fit_damper

    data = read_test_data(str(SAMPLE_DATA))
    low = data.current <= 0.5
    for name in ("time", "displacement", "velocity", "current", "force", "record"):
        setattr(data, name, getattr(data, name)[low])
    with pytest.raises(DamperDataError, match=r"currents span 0-0.5 A; .* coil's 0-0.8 A"):
        fit_damper(data, epochs=1)
