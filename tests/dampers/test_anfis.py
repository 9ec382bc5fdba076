"""The published ANFIS network and the damper built on it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mr_suspension_env.dampers import AnfisDamper, AnfisFileError, AnfisNetwork, sinusoid
from tests.dampers.properties import cycle_work, force_bound

DATA = Path(__file__).resolve().parents[2] / "mr_suspension_env/dampers/data/anfis_paper.json"
X, V_IN, V_OUT = 0.025, 2 * math.pi * 0.5 * 0.025, 2 * math.pi * 1.5 * 0.025
currents = st.floats(0.0, 0.8)


def plain_network(u_mm: float, du_mm_s: float, current: float) -> float:
    """Eq. (1)-(5) written out rule by rule, with the rule numbering of Table 2.

    Rule k pairs displacement MF d, velocity MF v and current MF c as
    k = 18 (d - 1) + 3 (v - 1) + c (1-based), see shared/data/README.md.
    """
    doc = json.loads(DATA.read_text())
    mfs = [list(zip(i["sigma"], i["center"], strict=True)) for i in doc["inputs"]]
    numerator = denominator = 0.0
    for d, (sd, cd) in enumerate(mfs[0], start=1):
        for v, (sv, cv) in enumerate(mfs[1], start=1):
            for c, (sc, cc) in enumerate(mfs[2], start=1):
                w = (
                    math.exp(-((u_mm - cd) ** 2) / (2 * sd**2))
                    * math.exp(-((du_mm_s - cv) ** 2) / (2 * sv**2))
                    * math.exp(-((current - cc) ** 2) / (2 * sc**2))
                )
                p, q, r, s = doc["consequents"][18 * (d - 1) + 3 * (v - 1) + c - 1]
                numerator += w * (p * u_mm + q * du_mm_s + r * current + s)
                denominator += w
    return numerator / denominator


def ring_point(s: float, fraction: float) -> tuple[float, float]:
    """A point (d [m], v [m/s]) of the training ring: d = s X, between the two ellipses."""
    peak = V_IN + fraction * (V_OUT - V_IN)
    return s * X, peak * math.sqrt(max(1 - s * s, 0.0))


# ------------------------------------------------------------------ the published network
def test_parameter_file_matches_paper_text() -> None:
    """Spot values typed from the paper's Tables 1 and 2."""
    doc = json.loads(DATA.read_text())
    disp, vel, cur = doc["inputs"]
    assert (disp["sigma"][0], disp["center"][0]) == (2.2251, -26.8591)
    assert (vel["sigma"][5], vel["center"][5]) == (42.9377, 261.5860)
    assert (cur["sigma"][2], cur["center"][2]) == (0.2310, 1.2153)
    rules = doc["consequents"]
    assert len(rules) == 90
    assert rules[16] == [-1077.4814, -119.2392, -294.9512, 50.9381]  # rule 17
    assert rules[77] == [2.5621, -1.1928, -793.5094, 595.7733]  # rule 78
    assert rules[89] == [192.6938, -6.2024, 11.6265, 8.9400]  # rule 90


@pytest.mark.parametrize(
    ("u", "du", "i"),
    [
        (0.0, 0.0, 0.8),
        (12.0, -150.0, 0.3),
        (-24.0, 30.0, 0.0),
        (3.0, 235.0, 0.8),
        (30.0, 300.0, 1.0),
    ],
)
def test_network_equals_rule_by_rule_evaluation(anfis: AnfisDamper, u, du, i) -> None:
    assert anfis.network_force(u, du, i) == pytest.approx(plain_network(u, du, i), rel=1e-12)


def test_network_is_vectorised_over_broadcast_shapes(anfis: AnfisDamper) -> None:
    u = np.linspace(-25, 25, 4)[:, None, None]
    du = np.linspace(-200, 200, 3)[None, :, None]
    i = np.array([0.0, 0.8])
    out = anfis.network_force(u, du, i)
    assert out.shape == (4, 3, 2)
    assert out[2, 1, 1] == pytest.approx(plain_network(u[2, 0, 0], du[0, 1, 0], 0.8), rel=1e-12)


def test_known_defects_of_the_raw_network(anfis: AnfisDamper) -> None:
    """The facts of shared/data/README.md that make a domain strategy necessary."""
    assert anfis.network_force(0, 0, 0.8) == pytest.approx(-1.33, abs=0.01)  # force at rest
    assert anfis.network_force(25, 236, 0.8) == pytest.approx(-800, rel=0.05)  # off the ellipse


def test_peak_forces_of_the_paper(anfis: AnfisDamper) -> None:
    """Section 3.2: 0.5 Hz peak 'nearly 3.2 kN' at 0.8 A, about 0.7 kN at 0 A, MR effect ~4.5."""
    _, d, v = sinusoid(X, 0.5, samples_per_cycle=4000)
    peak_0 = anfis.force(d, v, 0.0).max()
    peak_8 = anfis.force(d, v, 0.8).max()
    assert 650 < peak_0 < 800
    assert 3.05e3 < peak_8 < 3.3e3
    assert 4.0 < peak_8 / peak_0 < 5.0


# ------------------------------------------------------------ property 1: equal on the ring
@settings(max_examples=200, deadline=None)
@given(st.floats(-1, 1), st.floats(0, 1), currents, st.booleans())
def test_equals_published_network_on_training_ring(anfis, s, fraction, current, compress) -> None:
    d, v = ring_point(s, fraction)
    v = -v if compress else v
    raw = 1e3 * anfis.network_force(1e3 * d, 1e3 * v, current)
    assert anfis.force(d, v, current) == pytest.approx(raw, rel=1e-9, abs=1e-9)
    assert anfis.domain_excess(d, v) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("frequency", [0.5, 0.75, 1.0, 1.25, 1.5])
def test_training_sinusoids_use_the_network_exactly(anfis: AnfisDamper, frequency: float) -> None:
    _, d, v = sinusoid(X, frequency)
    for current in (0.0, 0.4, 0.8):
        raw = 1e3 * anfis.network_force(1e3 * d, 1e3 * v, current)
        np.testing.assert_allclose(anfis.force(d, v, current), raw, rtol=1e-9)


# -------------------------------------------------- property 2: continuous, finite, bounded
def test_bounded_on_a_wide_grid(anfis: AnfisDamper) -> None:
    d = np.linspace(-0.2, 0.2, 161)[:, None, None]  # far past the 70 mm stroke
    v = np.linspace(-2.5, 2.5, 201)[None, :, None]
    i = np.linspace(0, 0.8, 9)
    force = anfis.force(d, v, i)
    assert np.all(np.isfinite(force))
    assert np.all(np.abs(force) <= force_bound(v))


@settings(max_examples=300, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(-3.0, 3.0), currents)
def test_bounded_anywhere(anfis, d, v, current) -> None:
    assert abs(anfis.force(d, v, current)) <= force_bound(np.array(v))


@settings(max_examples=200, deadline=None)
@given(st.floats(0, 2 * math.pi), currents, st.sampled_from(["inner", "outer", "stroke"]))
def test_continuous_across_the_ring_boundaries(anfis, angle, current, where) -> None:
    """Points 1e-9 (in elliptic radius) either side of a boundary differ by under 0.01 N.

    A jump would stay finite as the points close in; the network's slope gives ~1e-5 N.
    """
    r = np.array([1 - 1e-9, 1 + 1e-9])
    if where == "stroke":  # along the stroke axis through the pinch points (+-X, 0)
        d = r * X * math.copysign(1, math.cos(angle))
        v = np.full(2, 1e-12 * math.sin(angle))
    else:
        peak = V_IN if where == "inner" else V_OUT
        d, v = r * X * math.cos(angle), r * peak * math.sin(angle)
    f = anfis.force(d, v, current)
    assert abs(f[1] - f[0]) < 1e-2


def test_continuous_everywhere_on_a_fine_grid(anfis: AnfisDamper) -> None:
    """Halving the grid spacing halves the largest step between neighbours: no jumps."""

    def largest_step(n: int, current: float) -> float:
        d = np.linspace(-0.05, 0.05, n)[:, None]  # past the trained amplitude
        v = np.linspace(-0.5, 0.5, n)[None, :]  # past the trained velocity
        f = anfis.force(d, v, current)
        return max(np.abs(np.diff(f, axis=0)).max(), np.abs(np.diff(f, axis=1)).max())

    for current in (0.0, 0.8):
        assert largest_step(801, current) / largest_step(401, current) < 0.6


# ------------------------------------------------------------------- property 3: passive
@pytest.mark.parametrize("amplitude", [0.001, 0.005, 0.015, 0.025, 0.035])
@pytest.mark.parametrize("frequency", [0.2, 1.0, 3.0, 10.0, 20.0])
def test_every_sinusoidal_cycle_dissipates(anfis, amplitude, frequency) -> None:
    for current in np.linspace(0, 0.8, 5):
        assert cycle_work(anfis, amplitude, frequency, current) > 0


@settings(max_examples=60, deadline=None)
@given(st.floats(0.001, 0.035), st.floats(0.2, 20.0), currents)
def test_random_sinusoidal_cycles_dissipate(anfis, amplitude, frequency, current) -> None:
    assert cycle_work(anfis, amplitude, frequency, current, samples=2000) > 0


def test_odd_part_has_the_sign_of_velocity(anfis: AnfisDamper) -> None:
    """F(d, v) > F(d, -v) for v > 0: the reason every symmetric cycle dissipates."""
    d = np.linspace(-0.06, 0.06, 241)[:, None, None]
    v = np.geomspace(1e-4, 2.5, 200)[None, :, None]
    i = np.linspace(0, 0.8, 9)
    assert np.all(anfis.force(d, v, i) - anfis.force(d, -v, i) > 0)


def test_passivity_margin(anfis: AnfisDamper) -> None:
    """The least odd-part damping on the closed ring: positive for the published network,
    negative for a sign-flipped one; a finer grid agrees (it is not a grid artefact)."""
    margin = anfis.passivity_margin()
    assert margin > 0
    assert anfis.passivity_margin(angles=1441, radii=21, currents=9) == pytest.approx(
        margin, rel=0.05
    )
    flipped = AnfisNetwork(anfis.network.inputs, -anfis.network.consequents)
    assert AnfisDamper(flipped, post_yield_damping=0.0).passivity_margin() < 0


@pytest.mark.parametrize("amplitude", [0.002, 0.01, 0.025, 0.035])
@pytest.mark.parametrize("frequency", [0.5, 2.0, 10.0])
def test_cycles_dissipate_even_with_adversarial_current(anfis, amplitude, frequency) -> None:
    """Choosing at each instant the current that minimises F v still leaves a net loss."""
    samples = 2000
    _, d, v = sinusoid(amplitude, frequency, samples_per_cycle=samples)
    power = anfis.force(d[:, None], v[:, None], np.linspace(0, 0.8, 17)) * v[:, None]
    assert power.min(axis=1).sum() / (samples * frequency) > 0


# ---------------------------------------------------------------- property 4: no force at rest
def test_no_force_at_rest(anfis: AnfisDamper) -> None:
    i = np.linspace(0, 0.8, 81)
    assert np.all(np.abs(anfis.force(0.0, 0.0, i)) < 20.0)
    assert np.all(np.abs(anfis.force(1e-5, 1e-5, i)) < 20.0)  # and continuously so


# ----------------------------------------------------------------- property 5: the MR effect
@pytest.mark.parametrize("frequency", np.linspace(0.5, 1.5, 6))
def test_more_current_dissipates_more_on_the_training_ring(anfis, frequency) -> None:
    work = [cycle_work(anfis, X, frequency, i) for i in np.linspace(0, 0.8, 17)]
    assert np.all(np.diff(work) > 0)


# ------------------------------------------------------------------------ domain reporting
def test_domain_excess_values(anfis: AnfisDamper) -> None:
    assert anfis.domain_excess(0.0, 0.0) == 1.0  # the centre of the inner ellipse
    assert anfis.domain_excess(2 * X, 0.0) == pytest.approx(1.0)  # twice the amplitude
    assert anfis.domain_excess(0.0, 1.5 * V_OUT) == pytest.approx(0.5)
    assert anfis.domain_excess(0.0, 0.5 * V_IN) == pytest.approx(0.5)
    assert anfis.outside_domain([0.0, 0.0], [0.5 * V_OUT, 1.01 * V_OUT]).tolist() == [
        False,
        True,
    ]


def test_post_yield_damping_comes_from_the_network(anfis: AnfisDamper) -> None:
    """Secant of the raw network at d = 0 between the 1.25 Hz and 1.5 Hz peak velocities."""
    v_hi, v_lo = 1e3 * V_OUT, 1e3 * (V_OUT - 0.25 * (V_OUT - V_IN))
    slopes = [
        (
            anfis.network_force(0, v_hi, i)
            - anfis.network_force(0, -v_hi, i)
            - anfis.network_force(0, v_lo, i)
            + anfis.network_force(0, -v_lo, i)
        )
        / 2
        / (v_hi - v_lo)
        for i in np.linspace(0, 0.8, 9)
    ]
    assert anfis.post_yield_damping == pytest.approx(1e6 * np.mean(slopes), rel=1e-12)
    beyond = anfis.force(0.0, V_OUT + 0.1, 0.4) - anfis.force(0.0, V_OUT, 0.4)
    assert beyond == pytest.approx(0.1 * anfis.post_yield_damping, rel=1e-9)


# ---------------------------------------------------------------------- bad input and files
def test_bad_inputs_fail_clearly(anfis: AnfisDamper) -> None:
    with pytest.raises(ValueError, match="displacement must be finite"):
        anfis.force(float("nan"), 0.0, 0.4)
    with pytest.raises(ValueError, match="velocity must be finite"):
        anfis.force(0.0, float("inf"), 0.4)
    with pytest.raises(ValueError, match=r"current must lie in \[0.0, 0.8\] A"):
        anfis.force(0.0, 0.1, 0.9)
    with pytest.raises(ValueError, match=r"current must lie in \[0.0, 0.8\] A"):
        anfis.force(0.0, 0.1, -0.1)
    with pytest.raises(ValueError, match="do not broadcast"):
        anfis.force(np.zeros(3), np.zeros(4), 0.4)
    with pytest.raises(TypeError, match="real number"):
        anfis.force("a", 0.0, 0.4)


def _document() -> dict:
    return json.loads(DATA.read_text())


@pytest.mark.parametrize(
    ("corrupt", "message"),
    [
        (lambda d: d.pop("consequents"), "missing key 'consequents'"),
        (lambda d: d["consequents"].pop(), r"shape \(n_rules, n_inputs \+ 1\) = \(90, 4\)"),
        (lambda d: d["consequents"][3].__setitem__(1, float("nan")), "finite"),
        (lambda d: d["consequents"][3].__setitem__(1, "x"), "list of numbers"),
        (lambda d: d["inputs"][1]["sigma"].__setitem__(0, -1.0), "sigma must be > 0"),
        (lambda d: d["inputs"][0]["center"].pop(), "equally long"),
        (lambda d: d["inputs"][1].__setitem__("unit", "m/s"), "damper ANFIS needs inputs"),
        (lambda d: d.__setitem__("format", "other"), "'format' must be"),
        (lambda d: d.__setitem__("version", 7), "'version' must be 1"),
        (lambda d: d["training_domain"].pop("amplitude_mm"), "'training_domain' needs"),
    ],
)
def test_corrupt_parameter_files_are_refused(tmp_path, corrupt, message) -> None:
    doc = _document()
    corrupt(doc)
    path = tmp_path / "model.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(AnfisFileError, match=message):
        AnfisDamper.from_file(path)


def test_invalid_json_is_refused(tmp_path) -> None:
    path = tmp_path / "broken.json"
    path.write_text(DATA.read_text()[:500])
    with pytest.raises(AnfisFileError, match="not valid JSON"):
        AnfisDamper.from_file(path)


def test_file_round_trip(tmp_path, anfis: AnfisDamper) -> None:
    path = tmp_path / "model.json"
    path.write_text(
        json.dumps(anfis.network.to_dict() | {"training_domain": _document()["training_domain"]})
    )
    again = AnfisDamper.from_file(path)
    d, v = np.linspace(-0.05, 0.05, 7), np.linspace(-1, 1, 7)
    np.testing.assert_array_equal(again.force(d, v, 0.3), anfis.force(d, v, 0.3))
