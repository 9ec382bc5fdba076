"""The modified LuGre damper, eq. (6)-(7), as printed and as identified again."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mr_suspension_env.dampers import (
    AnfisDamper,
    LuGreDamper,
    LuGreFileError,
    relative_error,
    sinusoid,
)
from mr_suspension_env.engine.rig import drive
from tests.dampers.properties import cycle_work, force_bound

X = 0.025
FREQUENCIES = (0.50, 0.75, 1.00, 1.25, 1.50)
TABLE_CURRENTS = (0.0, 0.4, 0.8)


def steady_loop(model: LuGreDamper, amplitude: float, frequency: float, current: float, n=2000):
    _, d, v = sinusoid(amplitude, frequency, samples_per_cycle=n)
    return d, v, model.force(d, v, current, model.steady_state(d, v, amplitude, current))


def test_table_3_as_printed() -> None:
    paper = LuGreDamper.from_paper()
    at_0 = paper.parameters(0.0)
    assert [float(at_0[p]) for p in ("A", "B", "C", "alpha", "a0")] == [
        0.0046,
        0.2158,
        0.0094,
        0.9108,
        1.6136e-15,
    ]
    i = 0.8  # Table 3 written out by hand
    assert float(paper.parameters(i)["B"]) == pytest.approx(
        -2.9575 * i**3 + 3.0794 * i**2 + 0.5319 * i + 0.2158, rel=1e-12
    )


def test_table_3_does_not_reproduce_the_paper(anfis: AnfisDamper) -> None:
    """With a0 = 1.6e-15 the printed model misses the ANFIS loops by far more than Table 4."""
    paper = LuGreDamper.from_paper()
    _, d, v = sinusoid(X, 1.0)
    errors = []
    for current in TABLE_CURRENTS:
        z = paper.steady_state(d, v, X, current)
        errors.append(relative_error(anfis.force(d, v, current), paper.force(d, v, current, z)))
    assert min(errors) > 0.17  # the paper reports 7-11 % at 1.00 Hz


def test_force_is_equation_6(lugre: LuGreDamper) -> None:
    d, v, z, i = 0.01, -0.12, 0.0004, 0.3
    p = {k: float(x) for k, x in lugre.parameters(i).items()}
    v_mm, z_mm = 1e3 * v, 1e3 * z
    z_dot = v_mm - p["a0"] * abs(v_mm) * z_mm
    expected = p["A"] * z_dot + p["B"] * z_mm - p["C"] * abs(v_mm) ** p["alpha"]
    assert lugre.force(d, v, i, [z]) == pytest.approx(1e3 * expected, rel=1e-12)
    assert lugre.state_derivative(d, v, i, [z])[0] == pytest.approx(1e-3 * z_dot, rel=1e-12)


@pytest.mark.parametrize("current", [0.0, 0.5, 0.8])
@pytest.mark.parametrize("frequency", [1.0, 8.0])
def test_rig_integration_matches_the_analytic_orbit(lugre, current, frequency) -> None:
    """RK4 through the rig, started at rest, converges onto the closed-form periodic orbit."""
    n, cycles = 2000, 4
    _, d, v = sinusoid(X, frequency, cycles=cycles, samples_per_cycle=n)
    _force, states = drive(lugre, -d, -v, current, dt=1 / (n * frequency), return_state=True)
    last = slice((cycles - 1) * n, None)
    exact = lugre.steady_state(-d[last], -v[last], X, current)
    np.testing.assert_allclose(states[last], exact, rtol=1e-6, atol=1e-9)


# -------------------------------------------------------------- the identification (Table 4)
def relative_error_table(model: LuGreDamper, anfis: AnfisDamper) -> np.ndarray:
    table = np.empty((len(FREQUENCIES), len(TABLE_CURRENTS)))
    for r, f in enumerate(FREQUENCIES):
        for c, i in enumerate(TABLE_CURRENTS):
            d, v, force = steady_loop(model, X, f, i)
            table[r, c] = relative_error(anfis.force(d, v, i), force)
    return table


def test_identified_model_meets_the_table_4_target(lugre, anfis) -> None:
    """Issue 2 target: mean RE at most 10 %, none above 15 % (the paper's: 11 %, 17 %)."""
    table = relative_error_table(lugre, anfis)
    assert table.mean() <= 0.10
    assert table.max() <= 0.15


def test_identified_file_records_its_fits(lugre: LuGreDamper) -> None:
    from importlib import resources

    doc = json.loads(
        resources.files("mr_suspension_env.dampers")
        .joinpath("data/lugre_identified.json")
        .read_text()
    )
    assert doc["per_current_fit"]["current_a"] == pytest.approx(np.arange(0, 0.81, 0.1))
    assert max(doc["per_current_fit"]["relative_error_1hz"]) < 0.10


# ---------------------------------------------------------------------- physical properties
def test_bounded(lugre: LuGreDamper) -> None:
    """On the invariant set |z| <= 1/a0 the force obeys the bound of properties.py up to
    2.5 m/s."""
    v = np.linspace(-2.5, 2.5, 501)[:, None, None]
    i = np.linspace(0, 0.8, 17)[None, :, None]
    z_max = 1e-3 / lugre.parameters(i)["a0"]  # m
    z = (z_max * np.linspace(-1, 1, 21))[..., None]
    force = lugre.force(0.0, v, i, z)
    assert np.all(np.abs(force) <= force_bound(v))


@settings(max_examples=12, deadline=None)
@given(st.floats(0.001, 0.035), st.floats(0.2, 20.0), st.floats(0.0, 0.8))
def test_driven_cycles_stay_bounded_and_dissipate(lugre, amplitude, frequency, current) -> None:
    samples = 500
    _, d, v = sinusoid(amplitude, frequency, cycles=3, samples_per_cycle=samples)
    force = drive(lugre, d, v, current, dt=1 / (samples * frequency), substeps=4)
    assert np.all(np.abs(force) <= force_bound(v))
    last = slice(2 * samples, None)
    assert np.sum(force[last] * v[last]) > 0


@pytest.mark.parametrize("amplitude", [0.001, 0.005, 0.015, 0.025, 0.035])
@pytest.mark.parametrize("frequency", [0.2, 1.0, 5.0, 20.0])
def test_every_sinusoidal_cycle_dissipates(lugre, amplitude, frequency) -> None:
    for current in np.linspace(0, 0.8, 5):
        _d, v, force = steady_loop(lugre, amplitude, frequency, current)
        assert np.sum(force * v) > 0
    assert cycle_work(lugre, amplitude, frequency, 0.8, samples=1000) > 0  # through the rig


def test_no_force_at_rest(lugre: LuGreDamper) -> None:
    i = np.linspace(0, 0.8, 81)
    assert np.all(np.abs(lugre.force(0.0, 0.0, i)) < 20.0)


@pytest.mark.parametrize("frequency", np.linspace(0.5, 1.5, 6))
def test_more_current_dissipates_more_on_the_training_ring(lugre, frequency) -> None:
    work = []
    for i in np.linspace(0, 0.8, 17):
        _d, v, force = steady_loop(lugre, X, frequency, i)
        work.append(np.sum(force * v))
    assert np.all(np.diff(work) > 0)


# --------------------------------------------------------------------------------- files
def test_unphysical_parameters_are_refused(lugre: LuGreDamper) -> None:
    doc = lugre.to_dict()
    doc["polynomials"]["B"] = [0.0, 0.0, -1.0, 0.1]  # B < 0 above 0.1 A
    with pytest.raises(LuGreFileError, match=r"\['B'\] leave the physical range"):
        LuGreDamper.from_dict(doc)


@pytest.mark.parametrize(
    ("corrupt", "message"),
    [
        (lambda d: d["polynomials"].pop("a0"), r"missing \['a0'\]"),
        (lambda d: d["polynomials"].__setitem__("A", [1.0, 2.0]), "needs 4 coefficients"),
        (lambda d: d["polynomials"]["C"].__setitem__(0, float("nan")), "finite"),
        (lambda d: d["units"].__setitem__("force", "N"), "'units' must be"),
        (lambda d: d.__setitem__("format", "x"), "'format' must be"),
    ],
)
def test_corrupt_files_are_refused(tmp_path, lugre, corrupt, message) -> None:
    doc = lugre.to_dict()
    corrupt(doc)
    path = tmp_path / "lugre.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(LuGreFileError, match=message):
        LuGreDamper.from_file(path)


def test_state_shape_is_checked(lugre: LuGreDamper) -> None:
    with pytest.raises(ValueError, match="last axis of length 1"):
        lugre.force(0.0, 0.1, 0.4, np.zeros(2))
    with pytest.raises(ValueError, match="current must lie in"):
        lugre.force(0.0, 0.1, 1.0)
