"""Road profiles seen by the tyre, as functions of time for a vehicle at constant speed.

Every road exposes ``reset(rng)`` (draw a new realisation, for random roads) and
``elevation(t)`` [m] and ``velocity(t)`` [m/s, vertical] for arrays of time [s]. Roads are
passed to the environment as instances or by name through :func:`make_road`.

Modules: :mod:`~mr_suspension_env.roads.iso8608` (the ISO 8608 random road of a shaping filter,
generated as the car drives: the default), :mod:`~mr_suspension_env.roads.harmonic` (the ISO
8608 road by harmonic superposition), :mod:`~mr_suspension_env.roads.spline` (the cubic
Hermite interpolation between grid points),
:mod:`~mr_suspension_env.roads.shapes` (bump, pothole, sine, chirp, recorded profile) and
:mod:`~mr_suspension_env.roads.kernel` (how the compiled core evaluates each road).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mr_suspension_env.base.random import normal_pairs
from mr_suspension_env.base.resolver import resolve
from mr_suspension_env.roads.base import FlatRoad, Road, SpatialRoad
from mr_suspension_env.roads.harmonic import HarmonicISO8608Road
from mr_suspension_env.roads.iso8608 import (
    ISO8608_CLASSES,
    ISO8608_N0,
    ISO8608Road,
    filter_nodes,
    shaping_filter,
)
from mr_suspension_env.roads.shapes import BumpRoad, ChirpRoad, PotholeRoad, ProfileRoad, SineRoad
from mr_suspension_env.roads.spline import interpolate_periodic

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
