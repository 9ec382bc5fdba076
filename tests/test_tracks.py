"""Roads under two wheel tracks: the isotropic coherence, the generated tracks' spectra, and
the grids the half and full car ride."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import integrate, signal

from mr_suspension_env.roads import BumpRoad, ISO8608Road
from mr_suspension_env.roads.tracks import (
    ELEVATION,
    SLOPE,
    ISO8608Tracks,
    SameTracks,
    SidedTracks,
    isotropic_coherence,
    track_at,
)


def _isotropic_by_quadrature(n: float, width: float) -> float:
    """The coherence of two tracks on an isotropic surface whose spectrum falls as kappa^-3
    (an n^-2 profile PSD): int S(sqrt(n^2 + m^2)) cos(2 pi m B) dm / int S(...) dm."""
    spectrum = lambda m: (n * n + m * m) ** -1.5  # noqa: E731
    cross = integrate.quad(spectrum, 0, np.inf, weight="cos", wvar=2 * math.pi * width)[0]
    return cross / integrate.quad(spectrum, 0, np.inf)[0]


@pytest.mark.parametrize("n", [0.02, 0.1, 0.3, 1.0])
def test_the_isotropic_coherence_is_the_surface_integral(n: float) -> None:
    assert isotropic_coherence(n, 1.6) == pytest.approx(_isotropic_by_quadrature(n, 1.6), rel=1e-6)
    assert isotropic_coherence(0.0, 1.6) == 1.0


def test_generated_tracks_have_the_class_psd_and_the_isotropic_coherence() -> None:
    """Welch spectra over 24 realisations of 800 m: each track's PSD within 10 % of the
    filter's; the co-spectrum over the PSD, averaged over eight bands from 0.05 to 3
    cycles/m, within 0.02 of x K1(x) averaged alike (ISO class C, B = 1.6 m)."""
    road = ISO8608Tracks("C", 20.0)
    rng = np.random.default_rng(0)
    fs = 1 / road.dx
    psd, cross = 0.0, 0.0
    for _ in range(24):
        road.reset(rng)
        z = road.grid(800.0, 1.6)[:, ELEVATION]
        n, p_left = signal.welch(z[0], fs=fs, nperseg=4096)
        _, p_right = signal.welch(z[1], fs=fs, nperseg=4096)
        _, p_lr = signal.csd(z[0], z[1], fs=fs, nperseg=4096)
        psd, cross = psd + (p_left + p_right) / 2, cross + p_lr.real
    band = (n > 0.05) & (n < 3.0)
    np.testing.assert_allclose(psd[band] / 24, road.psd(n[band]), rtol=0.1)
    edges = np.geomspace(0.05, 3.0, 9)
    for lo, hi in itertools.pairwise(edges):
        inside = (n >= lo) & (n < hi)
        estimate = np.mean(cross[inside] / psd[inside])
        assert estimate == pytest.approx(np.mean(isotropic_coherence(n[inside], 1.6)), abs=0.02)


def test_tracks_start_level_and_reseed_reproducibly() -> None:
    road = ISO8608Tracks("D", 15.0)
    road.reset(np.random.default_rng(3))
    first = road.grid(100.0, 1.5)
    assert np.all(first[:, ELEVATION, 0] == 0.0)
    np.testing.assert_array_equal(road.grid(100.0, 1.5), first)  # the grid is the draw's
    road.reset(np.random.default_rng(3))
    np.testing.assert_array_equal(road.grid(100.0, 1.5), first)
    assert first.shape == (2, 2, road.nodes(100.0))
    # a grid reaching further ahead holds the same realisation, extended periodically
    longer = road.grid(100.0, 1.5, ahead=600.0)
    np.testing.assert_array_equal(longer[..., : first.shape[2]], first)
    period = 1 << (road.nodes(100.0) - 1).bit_length()
    np.testing.assert_array_equal(longer[..., period : period + 10], longer[..., :10])


def test_same_tracks_of_the_filter_road_are_its_nodes_and_profile() -> None:
    """The grid holds the filter's own nodes, so the kernel's spline between them is the
    filter road's: the quarter car's elevations."""
    iso = ISO8608Road("C", 20.0)
    tracks = SameTracks(iso)
    tracks.reset(np.random.default_rng(1))
    grid = tracks.grid(50.0, 1.6)[None]
    t = np.linspace(0.0, 2.4, 301)
    z, v = np.array([track_at.py_func(grid, 0, 1, iso.dx, iso.speed, 0.0, s) for s in t]).T
    np.testing.assert_array_equal(grid[0, 0], grid[0, 1])
    np.testing.assert_allclose(z, iso.elevation(t), rtol=0, atol=1e-14)
    np.testing.assert_allclose(v, iso.velocity(t), rtol=0, atol=1e-12)
    behind = [track_at.py_func(grid, 0, 0, iso.dx, iso.speed, 2.8, s)[0] for s in t]
    np.testing.assert_allclose(behind, iso.elevation(np.maximum(t - 2.8 / 20.0, 0.0)),
                               rtol=0, atol=1e-14)  # fmt: skip


def test_a_bump_on_one_side_leaves_the_other_level() -> None:
    bump = BumpRoad(height=0.04, length=0.5, speed=10.0, start=5.0)
    grid = SidedTracks(None, bump).grid(20.0, 1.6)
    x = np.arange(grid.shape[2]) * 0.025
    np.testing.assert_array_equal(grid[0], 0.0)
    np.testing.assert_allclose(grid[1, ELEVATION], bump.profile(x)[0])
    np.testing.assert_allclose(grid[1, SLOPE], bump.profile(x)[1])
    assert grid[1, ELEVATION].max() == pytest.approx(0.04, rel=1e-3)


def test_past_the_grid_the_road_is_nan_and_before_it_level() -> None:
    grid = SidedTracks(None, None, speed=10.0).grid(1.0, 1.6)[None]
    assert track_at.py_func(grid, 0, 0, 0.025, 10.0, 1.0, 0.05) == (0.0, 0.0)
    assert all(math.isnan(v) for v in track_at.py_func(grid, 0, 0, 0.025, 10.0, 0.0, 1.0))


def test_bad_track_roads_are_refused() -> None:
    with pytest.raises(ValueError, match="coherence"):
        ISO8608Tracks(coherence="diagonal")
    with pytest.raises(ValueError, match="speeds"):
        SidedTracks(BumpRoad(speed=10.0), BumpRoad(speed=20.0))
    with pytest.raises(ValueError, match="needs its speed"):
        SidedTracks(None, None)
    with pytest.raises(RuntimeError, match="reset"):
        ISO8608Tracks().grid(10.0, 1.6)
