"""ISO 2631-1 weighting and the episode metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from mr_suspension_env.metrics import (
    FIGURES,
    EpisodeMetrics,
    comfort_label,
    filter_transpose,
    vdv,
    we_filter,
    we_magnitude,
    weighted_acceleration,
    weighted_rms,
    wk_analog,
    wk_filter,
    wk_magnitude,
)

# From the ISO 2631-1 tables.
WK_TABLE = {0.5: 0.418, 1.0: 0.482, 4.0: 0.967, 6.3: 1.054, 10.0: 0.988, 20.0: 0.636}


def test_wk_magnitude_matches_the_standard() -> None:
    f = np.array(list(WK_TABLE))
    assert wk_magnitude(f) == pytest.approx(list(WK_TABLE.values()), rel=0.02)


@pytest.mark.parametrize("fs", [500.0, 1000.0])
def test_digital_wk_filter_matches_the_standard(fs: float) -> None:
    f = np.array(list(WK_TABLE))
    _, h = signal.sosfreqz(wk_filter(fs), worN=f, fs=fs)
    assert np.abs(h) == pytest.approx(list(WK_TABLE.values()), rel=0.02)


@pytest.mark.parametrize("fs", [100.0, 1000.0])
def test_digital_wk_filter_equals_scipys_bilinear_transform(fs: float) -> None:
    """The sections are each analogue section under the bilinear transform; scipy's
    bilinear_zpk of the whole analogue filter, paired by zpk2sos, is the same filter."""
    z, p, k = signal.bilinear_zpk(*signal.tf2zpk(*wk_analog()), fs=fs)
    noise = np.random.default_rng(0).standard_normal(20_000)
    expected = signal.sosfilt(signal.zpk2sos(z, p, k), noise)
    np.testing.assert_allclose(signal.sosfilt(wk_filter(fs), noise), expected, atol=1e-10)


def test_weighted_rms_and_vdv_of_a_sine() -> None:
    """A sine of amplitude A at 4 Hz: a_w = |Wk(4)| A / sqrt(2), VDV = |Wk| A (3 T / 8)^(1/4)."""
    dt, duration, amplitude = 1e-3, 120.0, 2.0
    t = np.arange(0, duration, dt)
    a = amplitude * np.sin(2 * math.pi * 4.0 * t)
    gain = WK_TABLE[4.0]
    assert weighted_rms(a, dt) == pytest.approx(gain * amplitude / math.sqrt(2), rel=0.02)
    assert vdv(a, dt) == pytest.approx(gain * amplitude * (3 * duration / 8) ** 0.25, rel=0.02)


@pytest.mark.parametrize(
    ("value", "label"),
    [
        (0.2, "not uncomfortable"),
        (0.315, "a little uncomfortable"),
        (0.6, "fairly uncomfortable"),
        (1.0, "uncomfortable"),
        (1.5, "very uncomfortable"),
        (2.5, "extremely uncomfortable"),
    ],
)
def test_comfort_labels_of_annex_c(value: float, label: str) -> None:
    assert comfort_label(value) == label


def test_bad_metric_input() -> None:
    with pytest.raises(ValueError, match="only 'Wk'"):
        weighted_rms(np.ones(10), 1e-3, weighting="Wd")
    with pytest.raises(ValueError, match="finite"):
        weighted_rms(np.array([1.0, np.nan]), 1e-3)
    with pytest.raises(ValueError, match=">= 0"):
        comfort_label(-1.0)


def test_streaming_metrics_equal_one_shot_computation() -> None:
    rng = np.random.default_rng(0)
    dt, n = 2e-3, 5000
    acc = rng.normal(size=(2, n))
    defl = 0.01 * rng.normal(size=(2, n))
    load = 3000 + 500 * rng.normal(size=(2, n))
    load[0, 1000:1010] = 0.0  # one lift-off on car 0
    bump = np.zeros((2, n), dtype=bool)
    bump[1, [100, 101, 400]] = True  # two bump-stop contacts on car 1
    metrics = EpisodeMetrics(2, dt, 3000.0)
    for start in range(0, n, 5):
        block = slice(start, start + 5)
        metrics.update(
            acc[:, block],
            defl[:, block],
            load[:, block],
            bump[:, block],
            np.ones((2, 5)),
            np.zeros((2, 5)),
        )
    for i in range(2):
        result = metrics.result(i)
        assert result["weighted_rms"] == pytest.approx(float(weighted_rms(acc[i], dt)), rel=1e-10)
        assert result["vdv"] == pytest.approx(float(vdv(acc[i], dt)), rel=1e-10)
        assert result["deflection_rms"] == pytest.approx(np.sqrt(np.mean(defl[i] ** 2)), rel=1e-10)
        assert result["dynamic_tyre_load_rms"] == pytest.approx(
            np.sqrt(np.mean((load[i] - 3000) ** 2)) / 3000, rel=1e-10
        )
    assert set(metrics.result(0)) == {*FIGURES, "duration", "comfort"}
    assert metrics.result(0)["tyre_lift_offs"] == 1
    assert metrics.result(1)["bump_stop_contacts"] == 2
    assert weighted_acceleration(acc[0], dt).shape == (n,)


def _we_from_the_standard(f: np.ndarray) -> np.ndarray:
    """|We| restated from ISO 2631-1's definition with python-control: band limiting
    (Butterworth high pass 0.4 Hz, low pass 100 Hz) and the transition (1 + s/w3) /
    (1 + s/(Q4 w4) + s^2/w4^2), f3 = f4 = 1 Hz, Q4 = 0.63, no upward step."""
    import control

    w1, w2, w3, q4 = 2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 1.0, 0.63
    s = control.tf("s")
    high = s**2 / (s**2 + np.sqrt(2) * w1 * s + w1**2)
    low = w2**2 / (s**2 + np.sqrt(2) * w2 * s + w2**2)
    transition = (1 + s / w3) / (1 + s / (q4 * w3) + s**2 / w3**2)
    return np.abs((high * low * transition)(2j * np.pi * f))


def test_we_magnitude_matches_the_standards_definition() -> None:
    f = np.geomspace(0.1, 80.0, 40)
    np.testing.assert_allclose(we_magnitude(f), _we_from_the_standard(f), rtol=1e-9)
    # between the corners the transition makes acceleration into velocity: |We| -> f3 / f
    assert we_magnitude(8.0) == pytest.approx(1.0 / 8.0, rel=0.03)


@pytest.mark.parametrize("fs, tolerance", [(500.0, 0.01), (1000.0, 0.005)])
def test_digital_we_filter_matches_the_analogue_weighting(fs: float, tolerance: float) -> None:
    """From 0.5 to 20 Hz, within 1 % at the environment's 500 Hz samples (the bilinear
    transform's warping of the 100 Hz band limit: 0.53 % at 20 Hz) and 0.5 % at 1 kHz."""
    f = np.geomspace(0.5, 20.0, 20)
    _, h = signal.sosfreqz(we_filter(fs), worN=f, fs=fs)
    np.testing.assert_allclose(np.abs(h), we_magnitude(f), rtol=tolerance)


def test_the_filter_transpose_is_the_adjoint_of_the_filter():
    """<g, F x> = <F^T g, x> for the causal Wk and We filters F (from rest): what the bound's
    and the NMPC's gradients rely on."""
    rng = np.random.default_rng(0)
    x, g = rng.standard_normal((2, 3, 500))
    for sos in (wk_filter(500.0), we_filter(500.0)):
        forward = np.sum(g * signal.sosfilt(sos, x, axis=-1), axis=-1)
        np.testing.assert_allclose(forward, np.sum(filter_transpose(sos, g) * x, axis=-1),
                                   rtol=1e-10)  # fmt: skip
