"""Damper test data for training an ANFIS: reading and checking a test-data CSV, and the
training ring of the data (what the trained damper's domain strategy needs).

Test data (:func:`read_test_data`) is a CSV with a header row and these columns:

=====================  =========================================================
``time``               s, increasing within each test
``displacement_mm``    or ``displacement_m``
``velocity_mm_s``      or ``velocity_m_s``; optional, see below
``current_a``          coil current, A
``force_kn``           or ``force_n``; positive resists extension
``test``               optional: an identifier per test record
=====================  =========================================================

Records are separated by the ``test`` column, or else wherever time decreases. Without a
velocity column, the velocity is the derivative of the displacement: a zero-phase 4th-order
Butterworth low pass (cutoff ``velocity_cutoff_hz``, 10 Hz by default, well above the 0.5-1.5 Hz
tests of the paper and well below a displacement sensor's noise band) followed by central
differences, per record.

The trained damper's domain strategy (see the ANFIS module) needs the ring of the training
data: the amplitude is the largest |displacement|; each record's velocity amplitude is the
median of |v| / sqrt(1 - (d / X)^2) over its samples with |d| <= 0.8 X, and the ring spans
the smallest to the largest of those. This describes centred sinusoidal tests, like the
paper's; other excitations get the tightest ring of that form around them.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from mr_suspension_env.dampers.base import COIL_RANGE

#: A small sample of test data in this format, shipped with the package
#: (``experiments/make_sample_data.py``: the paper's protocol on its published network, with
#: noise); ``mr-suspension fit-anfis sample`` trains on it.
SAMPLE_DATA = resources.files("mr_suspension_env.dampers") / "data" / "sample_tests.csv"

UNIT_COLUMNS = {
    "displacement": {"displacement_mm": 1.0, "displacement_m": 1e3},  # -> mm
    "velocity": {"velocity_mm_s": 1.0, "velocity_m_s": 1e3},  # -> mm/s
    "force": {"force_kn": 1.0, "force_n": 1e-3},  # -> kN
}


class DamperDataError(ValueError):
    """A damper test-data CSV that is missing columns, malformed or physically inconsistent."""


@dataclass
class DamperTestData:
    """Damper test data in the network's units: mm, mm/s, A, kN; ``record`` per sample."""

    time: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    current: np.ndarray
    force: np.ndarray
    record: np.ndarray

    @property
    def inputs(self) -> np.ndarray:
        """(n, 3) array of displacement [mm], velocity [mm/s], current [A]."""
        return np.stack([self.displacement, self.velocity, self.current], axis=1)

    def training_domain(self) -> dict[str, Any]:
        """The ring of the data, in the parameter file's layout (see the module docstring)."""
        amplitude = float(np.max(np.abs(self.displacement)))
        peaks = []
        for r in np.unique(self.record):
            m = (self.record == r) & (np.abs(self.displacement) <= 0.8 * amplitude)
            if m.sum() >= 3:
                d, v = self.displacement[m], self.velocity[m]
                peaks.append(float(np.median(np.abs(v) / np.sqrt(1 - (d / amplitude) ** 2))))
        if not peaks or min(peaks) <= 0:
            raise DamperDataError("the data do not cover any motion inside 80 % of their amplitude")
        to_hz = 1.0 / (2 * math.pi * amplitude)
        return {
            "amplitude_mm": amplitude,
            "frequency_hz": [min(peaks) * to_hz, max(peaks) * to_hz],
            "current_a": coil_range(float(self.current.min()), float(self.current.max())),
        }


#: How close [A] a test's least and greatest current must come to the coil's range to stand
#: for it (a rig's 0.7999 A is the coil's 0.8 A).
CURRENT_TOLERANCE = 0.01


def coil_range(lo: float, hi: float) -> list[float]:
    """The currents a data set spans: the coil's range where its ends are within
    :data:`CURRENT_TOLERANCE` of it, else as measured."""
    ends = [lo, hi]
    for k, end in enumerate(COIL_RANGE):
        if abs(ends[k] - end) <= CURRENT_TOLERANCE:
            ends[k] = end
    return ends


def read_test_data(path: str | Path, velocity_cutoff_hz: float = 10.0) -> DamperTestData:
    """Read and validate a test-data CSV (columns in the module docstring)."""
    path = Path(path)

    def fail(message: str) -> DamperDataError:
        return DamperDataError(f"{path}: {message}")

    try:
        with path.open(newline="") as handle:
            reader = csv.DictReader(handle)
            names = reader.fieldnames or []
            rows = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as error:  # missing, binary or not CSV
        raise fail(f"cannot read it as CSV text ({error})") from None
    columns = _unit_columns(names, fail)
    if not rows:
        raise fail("no data rows")

    def column(name: str, scale: float = 1.0) -> np.ndarray:
        return _column(rows, name, scale, fail)

    t = column("time")
    d = column(*columns["displacement"])
    current = column("current_a")
    force = column(*columns["force"])
    if np.any(current < 0):
        bad = int(np.flatnonzero(current < 0)[0])
        raise fail(f"row {bad + 2}: current_a = {current[bad]:g} A; currents must be >= 0 A")
    record = _records(t, [row["test"] for row in rows] if "test" in names else None, fail)
    if "velocity" in columns:
        v = column(*columns["velocity"])
    else:
        v = np.empty_like(d)
        for r in np.unique(record):
            m = record == r
            v[m] = differentiate(t[m], d[m], velocity_cutoff_hz)
    return DamperTestData(t, d, v, current, force, record)


def _unit_columns(
    names: list[str], fail: Callable[[str], DamperDataError]
) -> dict[str, tuple[str, float]]:
    """The column and its scale to the network's unit of each quantity the header gives."""
    columns: dict[str, tuple[str, float]] = {}
    for quantity, choices in UNIT_COLUMNS.items():
        present = [c for c in choices if c in names]
        if len(present) > 1:
            raise fail(f"give {quantity} once, as one of {sorted(choices)}; got {present}")
        if present:
            columns[quantity] = (present[0], choices[present[0]])
        elif quantity != "velocity":
            raise fail(f"missing a {quantity} column: one of {sorted(choices)} (header: {names})")
    for required in ("time", "current_a"):
        if required not in names:
            raise fail(f"missing the column {required!r} (header: {names})")
    return columns


def _column(
    rows: list[dict[str, str]], name: str, scale: float, fail: Callable[[str], DamperDataError]
) -> np.ndarray:
    """The finite values of column ``name`` times ``scale``, or the row that is not."""
    try:
        values = np.array([float(row[name]) for row in rows]) * scale
    except (TypeError, ValueError):
        bad = next(k for k, row in enumerate(rows) if not _is_number(row[name]))
        raise fail(f"row {bad + 2}: {name} = {rows[bad][name]!r} is not a number") from None
    if not np.all(np.isfinite(values)):
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise fail(f"row {bad + 2}: {name} is NaN or infinite")
    return values


def _records(
    t: np.ndarray, labels: list[str] | None, fail: Callable[[str], DamperDataError]
) -> np.ndarray:
    """The record of each sample: by the ``test`` column's ``labels``, or else a new record
    wherever time decreases; time must increase within each."""
    if labels is not None:
        _, record = np.unique(labels, return_inverse=True)
        for r in np.unique(record):
            if np.any(np.diff(t[record == r]) <= 0):
                raise fail(
                    f"time must increase within test {labels[int(np.argmax(record == r))]!r}"
                )
        return record
    steps = np.diff(t)
    if np.any(steps == 0):
        raise fail(f"row {int(np.flatnonzero(steps == 0)[0]) + 3}: time repeats")
    return np.concatenate([[0], np.cumsum(steps < 0)])


def _is_number(text: Any) -> bool:
    try:
        float(text)
    except (TypeError, ValueError):
        return False
    return True


def differentiate(t: np.ndarray, x: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """d/dt of ``x`` after a zero-phase 4th-order Butterworth low pass at ``cutoff_hz``."""
    if t.size < 16:
        raise DamperDataError(f"a record needs at least 16 samples to differentiate; got {t.size}")
    dt = np.diff(t)
    if np.ptp(dt) > 1e-3 * np.mean(dt):
        raise DamperDataError("differentiating needs uniformly sampled time within each record")
    fs = 1.0 / float(np.mean(dt))
    if not 0 < cutoff_hz < 0.5 * fs:
        raise DamperDataError(f"velocity cutoff must lie in (0, {0.5 * fs:g}) Hz; got {cutoff_hz}")
    sos = signal.butter(4, cutoff_hz, fs=fs, output="sos")
    return np.gradient(signal.sosfiltfilt(sos, x), t)


__all__ = [
    "UNIT_COLUMNS",
    "DamperDataError",
    "DamperTestData",
    "differentiate",
    "read_test_data",
]
