"""Road profiles seen by the tyre, as functions of time for a vehicle at constant speed.

Every road exposes ``reset(rng)`` (draw a new realisation, for random roads) and
``elevation(t)`` [m] and ``velocity(t)`` [m/s, vertical] for arrays of time [s]. Roads are
passed to the environment as instances or by name through :func:`make_road`.

ISO 8608 random roads
---------------------
The displacement PSD of ISO 8608 is G_d(n) = G_d(n0) (n / n0)^-2 with n0 = 0.1 cycles/m and
class means G_d(n0) = 16, 64, 256, 1024, 4096, 16384, 65536, 262144 x 1e-6 m^3 for classes A
to H (the class mean, not its upper limit). Two generators draw it:

- :class:`ISO8608Road` (``"iso8608"``, the environment's default): a two-pole shaping filter
  sampled exactly on a 2.5 cm grid, generated as the car drives from a 64-bit key, so a batch
  of N cars needs constant memory per car. Its PSD is the class PSD between the corner
  frequencies ``n_min`` = 0.011 and ``n_max`` = 10 cycles/m, rolling off outside them.
- :class:`HarmonicISO8608Road` (``"iso8608_harmonic"``): harmonic superposition by inverse FFT,
  the class PSD exactly inside [n_min, n_max] and nothing outside, periodic and stored (the
  environment keeps one realisation per car: about 144 kB per car for a 450 m drive).

Both interpolate elevation and slope between grid points by cubic Hermite splines, so the
road velocity is the exact derivative of the elevation, and both start level (z(0) = 0).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mr_suspension_env.resolver import resolve
from mr_suspension_env.roads.base import FlatRoad, Road, SpatialRoad
from mr_suspension_env.roads.iso8608 import (
    ISO8608_CLASSES,
    ISO8608_N0,
    HarmonicISO8608Road,
    ISO8608Road,
    filter_nodes,
    interpolate_periodic,
    normal_pairs,
    shaping_filter,
)
from mr_suspension_env.roads.shapes import BumpRoad, ChirpRoad, PotholeRoad, ProfileRoad, SineRoad

__all__ = [
    "ISO8608_CLASSES",
    "ISO8608_N0",
    "ROADS",
    "BumpRoad",
    "ChirpRoad",
    "FlatRoad",
    "HarmonicISO8608Road",
    "ISO8608Road",
    "PotholeRoad",
    "ProfileRoad",
    "Road",
    "SineRoad",
    "SpatialRoad",
    "filter_nodes",
    "interpolate_periodic",
    "make_road",
    "normal_pairs",
    "shaping_filter",
]


def _profile(path: str | Path | None = None, **params: Any) -> ProfileRoad:
    return ProfileRoad.from_csv(path, **params) if path is not None else ProfileRoad(**params)


ROADS: dict[str, Any] = {
    cls.name: cls
    for cls in (
        ISO8608Road,
        HarmonicISO8608Road,
        BumpRoad,
        PotholeRoad,
        SineRoad,
        ChirpRoad,
        FlatRoad,
    )
} | {"profile": _profile}


def make_road(road: str | Road, **params: Any) -> Road:
    """Resolve a road by name (``iso8608``, ``iso8608_harmonic``, ``bump``, ``pothole``,
    ``sine``, ``chirp``, ``flat``, ``profile`` with ``path=`` a CSV or the arrays) with
    constructor ``params``, or pass an instance through."""
    return resolve("road", road, ROADS, Road, **params)
