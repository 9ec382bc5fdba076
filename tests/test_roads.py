"""Road profiles: the ISO 8608 generator against its PSD, and the deterministic roads."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from mr_suspension_env.roads import (
    ISO8608_CLASSES,
    BumpRoad,
    ChirpRoad,
    FlatRoad,
    HarmonicISO8608Road,
    ISO8608Road,
    PotholeRoad,
    ProfileRoad,
    SineRoad,
    make_road,
    normal_pairs,
)


def test_class_table_is_the_iso_8608_class_means() -> None:
    """ISO 8608: class means, not upper limits, in 1e-6 m^3 at n0 = 0.1 cycles/m."""
    expected = [16, 64, 256, 1024, 4096, 16384, 65536, 262144]
    assert [ISO8608_CLASSES[c] * 1e6 for c in "ABCDEFGH"] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("road_class", ["A", "C", "E", "H"])
def test_harmonic_psd_matches_the_class_psd(road_class: str) -> None:
    """Welch estimate within 15 % of G_d(n) = G_d(n0) (n/n0)^-2 in 0.05-5 cycles/m."""
    road = HarmonicISO8608Road(road_class, speed=20.0, length=4000.0)
    road.reset(np.random.default_rng(7))
    z, _ = road.grid
    n, psd = welch(z, fs=1 / road.dx, nperseg=2**15)
    g0 = ISO8608_CLASSES[road_class]
    for centre in np.geomspace(0.05, 5.0, 9):
        band = (n > centre / 1.25) & (n < centre * 1.25)
        expected = np.mean(g0 * (n[band] / 0.1) ** -2)
        assert np.mean(psd[band]) == pytest.approx(expected, rel=0.15)


@pytest.mark.parametrize("road_class", ["A", "C", "E", "H"])
def test_filter_road_psd_matches_the_class_psd(road_class: str) -> None:
    """Welch estimate of 100 km of the interpolated road (sampled at dx / 2): within 15 % of
    the ISO class PSD in 0.1-1 cycles/m, where the filter's corners change it by < 1.3 %, and
    within 15 % of the filter's own PSD from 0.02 to 10 cycles/m (the factor 2 of
    filtered white noise is the common mistake)."""
    road = ISO8608Road(road_class, speed=20.0)
    road.reset(np.random.default_rng(11))
    x = np.arange(0.0, 100e3, road.dx / 2)
    z, _ = road.profile(x)
    n, psd = welch(z, fs=2 / road.dx, nperseg=2**17)
    g0 = ISO8608_CLASSES[road_class]
    for centre in np.geomspace(0.02, 10.0, 12):
        band = (n > centre / 1.25) & (n < centre * 1.25)
        assert np.mean(psd[band]) == pytest.approx(np.mean(road.psd(n[band])), rel=0.15)
        if 0.1 <= centre <= 1.0:
            iso = np.mean(g0 * (n[band] / 0.1) ** -2)
            assert np.mean(psd[band]) == pytest.approx(iso, rel=0.15)


def test_filter_road_variance_is_the_integral_of_its_psd() -> None:
    """The exact discretisation keeps the stationary variance: the filter's covariance equals
    the closed-form integral of G(n), G0 n0^2 n_max^2 pi / (2 n_min n_max (n_min + n_max)), and
    500 km of samples reproduce it within 5 % (about 6000 correlation lengths)."""
    road = ISO8608Road("D")
    a, c = road.n_min, road.n_max
    analytic = road.g0 * 0.1**2 * c**2 * np.pi / (2 * a * c * (a + c))
    stationary = road.stationary @ road.stationary.T
    assert stationary[1, 1] == pytest.approx(analytic, rel=1e-9)
    road.reset(np.random.default_rng(2))
    _, z = road.nodes(round(500e3 / road.dx))
    assert np.var(z) == pytest.approx(analytic, rel=0.05)
    covariance = road.noise @ road.noise.T  # one step adds what the transition takes away
    phi = road.transition
    np.testing.assert_allclose(phi @ stationary @ phi.T + covariance, stationary, rtol=1e-9)


def test_road_noise_is_standard_normal() -> None:
    """SplitMix64 + Box-Muller pairs: mean 0, variance 1, uncorrelated, normal tails."""
    a, b = normal_pairs(12345, np.arange(500_000))
    for w in (a, b):
        assert abs(w.mean()) < 5e-3
        assert w.var() == pytest.approx(1.0, rel=0.01)
        assert np.mean(np.abs(w) > 3.0) == pytest.approx(0.0027, rel=0.1)
    assert abs(np.corrcoef(a, b)[0, 1]) < 5e-3
    assert abs(np.corrcoef(a[1:], a[:-1])[0, 1]) < 5e-3


@pytest.mark.parametrize("kind", [ISO8608Road, HarmonicISO8608Road])
def test_iso_road_is_reproducible_from_its_generator(kind) -> None:
    a, b = kind("C"), kind("C")
    a.reset(np.random.default_rng(3))
    b.reset(np.random.default_rng(3))
    t = np.linspace(0, 20, 1001)
    np.testing.assert_array_equal(a.elevation(t), b.elevation(t))
    b.reset(np.random.default_rng(4))
    assert not np.allclose(a.elevation(t), b.elevation(t))
    assert a.elevation(0.0) == 0.0  # starts level


def test_iso_road_needs_reset_and_a_known_class() -> None:
    for kind in (ISO8608Road, HarmonicISO8608Road):
        with pytest.raises(RuntimeError, match="reset"):
            kind("C").elevation(1.0)
    road = ISO8608Road("C")
    road.reset(np.random.default_rng(0))
    with pytest.raises(ValueError, match="starts at x = 0"):
        road.elevation(-1.0)
    with pytest.raises(ValueError, match=r"unknown ISO 8608 road class 'J'; choose one of \['A'"):
        ISO8608Road("J")


@pytest.mark.parametrize(
    "road",
    [
        ISO8608Road("D", speed=15.0),
        HarmonicISO8608Road("D", speed=15.0),
        BumpRoad(0.08, 0.6, speed=8.0, start=2.0),
        PotholeRoad(0.04, 0.3, speed=12.0, start=1.0),
        SineRoad(0.02, 3.0),
        ChirpRoad(0.01, 0.5, 10.0, 5.0),
        ProfileRoad([0.0, 10.0, 20.0, 40.0], [0.0, 0.1, -0.05, 0.0], speed=10.0),
    ],
    ids=lambda r: r.name,
)
def test_velocity_is_the_time_derivative_of_elevation(road) -> None:
    road.reset(np.random.default_rng(0))
    t = np.linspace(0.0, 6.0, 600_001)
    z = road.elevation(t)
    integrated = z[0] + np.concatenate(
        [[0.0], np.cumsum(0.5 * (road.velocity(t)[1:] + road.velocity(t)[:-1]) * np.diff(t))]
    )
    scale = max(np.abs(z).max(), 1e-3)
    assert np.abs(integrated - z).max() < 2e-3 * scale


def test_bump_and_pothole_shapes() -> None:
    bump = BumpRoad(height=0.1, length=0.5, speed=10.0, start=5.0)
    assert bump.elevation(np.array([0.0, 0.525, 0.55, 1.0])) == pytest.approx(
        [0.0, 0.1, 0.0, 0.0], abs=1e-12
    )
    pothole = PotholeRoad(depth=0.05, length=0.4, speed=10.0, start=1.0)
    assert pothole.elevation(0.12) == pytest.approx(-0.05)
    assert FlatRoad().elevation(np.ones(3)).tolist() == [0.0, 0.0, 0.0]


def test_profile_from_csv(tmp_path) -> None:
    path = tmp_path / "road.csv"
    path.write_text("distance,elevation\n0,0\n10,0.02\n20,0\n")
    road = ProfileRoad.from_csv(path, speed=5.0)
    assert road.elevation(1.0) == pytest.approx(0.01)  # 5 m along
    assert road.velocity(1.0) == pytest.approx(5.0 * 0.002)
    assert make_road("profile", path=path, speed=5.0).elevation(3.0) == pytest.approx(0.01)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("x,elevation\n0,0\n1,0\n", "'distance' and 'elevation'"),
        ("distance,elevation\n0,0\n1,abc\n", "must be a number"),
        ("distance,elevation\n0,0\n1,0\n1,0.1\n", "strictly increasing"),
        ("distance,elevation\n", "no data rows"),
        ("distance,elevation\n0,0\n1,nan\n", "finite"),
    ],
)
def test_bad_profile_csv_is_refused(tmp_path, text, message) -> None:
    path = tmp_path / "road.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        ProfileRoad.from_csv(path)


def test_make_road_refuses_unknown_names() -> None:
    with pytest.raises(ValueError, match=r"unknown road 'gravel'; choose one of \['bump'"):
        make_road("gravel")
    with pytest.raises(TypeError, match="cannot apply parameters"):
        make_road(FlatRoad(), speed=3.0)
