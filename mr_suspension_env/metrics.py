"""Ride comfort, road holding and suspension metrics (ISO 2631-1 and the usual quarter-car set).

ISO 2631-1 frequency weighting Wk (vertical whole-body vibration) is the product of

* band limiting: a 2nd-order Butterworth high pass at f1 = 0.4 Hz and low pass at f2 = 100 Hz;
* the acceleration-velocity transition (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2),
  f3 = f4 = 12.5 Hz, Q4 = 0.63;
* the upward step (s^2 + s w5/Q5 + w5^2) / (s^2 + s w6/Q6 + w6^2), f5 = 2.37 Hz, Q5 = 0.91,
  f6 = 3.35 Hz, Q6 = 0.91.

:func:`wk_filter` turns it into a digital filter (bilinear transform) for a sampling rate, so
weighting runs in the time domain, sample by sample if need be (:class:`EpisodeMetrics`). At
1 kHz (the environment's physics rate) it is within 0.5 % of the analogue |Wk| up to 20 Hz.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import MAX_SECTIONS, METRIC_SIZE, SUMS, M

FloatArray = NDArray[np.float64]

WK = {
    "f1": 0.4,
    "f2": 100.0,
    "f3": 12.5,
    "f4": 12.5,
    "q4": 0.63,
    "f5": 2.37,
    "q5": 0.91,
    "f6": 3.35,
    "q6": 0.91,
}

#: ISO 2631-1 Annex C: likely reactions to weighted RMS acceleration [m/s^2] (lower bounds).
COMFORT_LABELS = (
    (2.0, "extremely uncomfortable"),
    (1.25, "very uncomfortable"),
    (0.8, "uncomfortable"),
    (0.5, "fairly uncomfortable"),
    (0.315, "a little uncomfortable"),
    (0.0, "not uncomfortable"),
)


#: ISO 2631-1 We (rotational vibration, comfort): the band limiting of Wk and an
#: acceleration-velocity transition at f3 = f4 = 1 Hz, Q4 = 0.63, without an upward step
#: (ISO 2631-1:1997, Table 3), and the seat's axis factors for rotation [m/rad] (clause 8.2.2):
#: roll (about x) 0.63, pitch (about y) 0.40.
WE = {"f1": 0.4, "f2": 100.0, "f3": 1.0, "f4": 1.0, "q4": 0.63}
SEAT_ROTATION_FACTORS = {"roll": 0.63, "pitch": 0.40}


def _sections(
    weighting: dict[str, float], low_pass: bool = True
) -> list[tuple[list[float], list[float]]]:
    """An ISO 2631-1 weighting (:data:`WK` or :data:`WE`) as analogue sections (numerator,
    denominator in descending powers of s); ``low_pass=False`` leaves out the 100 Hz band
    limit."""
    w = {k: 2 * math.pi * v for k, v in weighting.items() if k.startswith("f")}
    q12 = 1 / math.sqrt(2)
    parts = [
        ([1.0, 0.0, 0.0], [1.0, w["f1"] / q12, w["f1"] ** 2]),  # high pass
        ([w["f2"] ** 2], [1.0, w["f2"] / q12, w["f2"] ** 2]),  # low pass
        ([1 / w["f3"], 1.0], [1 / w["f4"] ** 2, 1 / (weighting["q4"] * w["f4"]), 1.0]),  # a-v
    ]
    if "f5" in w:  # the upward step
        parts.append(([1.0, w["f5"] / weighting["q5"], w["f5"] ** 2],
                      [1.0, w["f6"] / weighting["q6"], w["f6"] ** 2]))  # fmt: skip
    if not low_pass:
        del parts[1]
    return parts


def wk_analog(low_pass: bool = True) -> tuple[FloatArray, FloatArray]:
    """Numerator and denominator (in s) of the analogue Wk weighting; ``low_pass=False``
    leaves out the 100 Hz band limit (for a controller running far below it)."""
    return _analog(WK, low_pass)


def _analog(weighting: dict[str, float], low_pass: bool) -> tuple[FloatArray, FloatArray]:
    """Numerator and denominator (in s) of an analogue ISO 2631-1 weighting."""
    num, den = np.array([1.0]), np.array([1.0])
    for b, a in _sections(weighting, low_pass):
        num, den = np.polymul(num, b), np.polymul(den, a)
    return num, den


def wk_magnitude(frequency: ArrayLike) -> FloatArray:
    """|Wk| of the analogue weighting at ``frequency`` [Hz]."""
    num, den = wk_analog()
    s = 2j * math.pi * np.asarray(frequency, dtype=float)
    return np.abs(np.polyval(num, s) / np.polyval(den, s))


def _bilinear(b: list[float], a: list[float], k: float) -> FloatArray:
    """The analogue section b(s) / a(s) (at most second order) as a digital second-order
    section (b0, b1, b2, 1, a1, a2) under s = k (z - 1) / (z + 1)."""

    def digital(c: list[float]) -> FloatArray:
        c2, c1, c0 = [0.0] * (3 - len(c)) + list(c)
        return np.array([c2 * k * k + c1 * k + c0, 2 * (c0 - c2 * k * k), c2 * k * k - c1 * k + c0])

    num, den = digital(b), digital(a)
    return np.r_[num, den] / den[0]


def wk_filter(sample_rate: float) -> FloatArray:
    """Second-order sections of the digital Wk filter at ``sample_rate`` [Hz]: each analogue
    section under the bilinear transform (scipy.signal's ``bilinear_zpk`` and ``zpk2sos`` give
    the same filter, tested; done here without them because importing scipy.signal takes
    longer than the rest of the environment's start-up)."""
    if not sample_rate > 2 * WK["f6"] * 4:
        raise ValueError(f"sample_rate must exceed {8 * WK['f6']:.1f} Hz for Wk; got {sample_rate}")
    return np.array([_bilinear(b, a, 2.0 * sample_rate) for b, a in _sections(WK)])


def we_filter(sample_rate: float) -> FloatArray:
    """Second-order sections of the digital We filter at ``sample_rate`` [Hz], as
    :func:`wk_filter`."""
    if not sample_rate > 8 * WK["f6"]:  # the same bound as Wk's: the rate of the core's samples
        raise ValueError(f"sample_rate must exceed {8 * WK['f6']:.1f} Hz for We; got {sample_rate}")
    return np.array([_bilinear(b, a, 2.0 * sample_rate) for b, a in _sections(WE)])


def we_magnitude(frequency: ArrayLike) -> FloatArray:
    """|We| of the analogue weighting at ``frequency`` [Hz]."""
    s = 2j * math.pi * np.asarray(frequency, dtype=float)
    value = np.ones_like(s)
    for b, a in _sections(WE):
        value = value * np.polyval(b, s) / np.polyval(a, s)
    return np.abs(value)


def _signal(name: str, values: ArrayLike) -> FloatArray:
    array = np.asarray(values, dtype=float)
    if array.ndim == 0 or array.shape[-1] == 0 or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be a non-empty finite array (time on the last axis)")
    return array


def weighted_acceleration(acceleration: ArrayLike, dt: float, weighting: str = "Wk") -> FloatArray:
    """Frequency-weighted acceleration (time on the last axis), filter starting at rest."""
    from scipy import signal

    if weighting != "Wk":
        raise ValueError(f"unknown weighting {weighting!r}; only 'Wk' (ISO 2631-1 vertical) exists")
    return signal.sosfilt(wk_filter(1.0 / dt), _signal("acceleration", acceleration), axis=-1)


def filter_transpose(sos: FloatArray, values: ArrayLike) -> FloatArray:
    """The transpose of the causal filter ``sos`` (second-order sections, from rest) applied
    to ``values`` (time on the last axis): the filter run backwards in time. For y = F x and
    a cost of y, d cost / d x = F^T (d cost / d y): how the bound and the NMPC take the
    gradient of a weighted acceleration's mean square."""
    from scipy import signal

    return signal.sosfilt(sos, _signal("values", values)[..., ::-1], axis=-1)[..., ::-1]


def weighted_rms(acceleration: ArrayLike, dt: float, weighting: str = "Wk") -> FloatArray:
    """ISO 2631-1 weighted RMS acceleration [m/s^2] of samples spaced ``dt`` [s]."""
    return np.sqrt(np.mean(weighted_acceleration(acceleration, dt, weighting) ** 2, axis=-1))


def vdv(acceleration: ArrayLike, dt: float, weighting: str = "Wk") -> FloatArray:
    """Vibration dose value (integral of a_w^4 dt)^(1/4) [m/s^1.75]."""
    return (np.sum(weighted_acceleration(acceleration, dt, weighting) ** 4, axis=-1) * dt) ** 0.25


def comfort_label(weighted_rms_acceleration: float) -> str:
    """ISO 2631-1 Annex C reaction for a weighted RMS acceleration [m/s^2].

    The Annex's ranges overlap; this returns the highest category whose lower bound is reached.
    """
    value = float(weighted_rms_acceleration)
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"weighted RMS acceleration must be finite and >= 0; got {value}")
    return next(label for bound, label in COMFORT_LABELS if value >= bound)


#: The figures of an episode that :meth:`EpisodeMetrics.result` gives as numbers (besides
#: them it gives the ``duration`` [s] and the ISO 2631-1 ``comfort`` label).
FIGURES = (
    "weighted_rms",  # m/s^2, a_w
    "vdv",  # m/s^1.75
    "body_acceleration_rms",  # m/s^2, unweighted
    "deflection_rms",  # m
    "deflection_max",  # m
    "dynamic_tyre_load_rms",  # of the static load
    "tyre_lift_offs",
    "bump_stop_contacts",
    "coil_power_mean",  # W
    "out_of_domain_share",  # of the samples
    "action_clips",
)


class EpisodeMetrics:
    """Running episode metrics for a batch of cars, updated with blocks of samples.

    ``update`` takes arrays of shape (n_cars, n_samples) at a fixed sample interval ``dt``
    and keeps only running sums, so memory does not grow with the episode. ``result(i)``
    returns the metrics of car ``i``; ``reset(mask)`` starts new episodes. All running
    figures of car i live in row i of :attr:`data` (the columns of
    :data:`mr_suspension_env.base.records.M`); pass ``data`` to keep them inside a larger
    array (the compiled environment core updates them there itself).
    """

    def __init__(
        self,
        n_cars: int,
        dt: float,
        static_tyre_load: float | ArrayLike,
        data: FloatArray | None = None,
    ) -> None:
        self.n, self.dt = n_cars, dt
        #: each car's static tyre load [N] (one value given: every car's)
        self.static_load = np.broadcast_to(np.asarray(static_tyre_load, float), (n_cars,)).copy()
        self.sos = wk_filter(1.0 / dt)
        if self.sos.shape[0] > MAX_SECTIONS:  # pragma: no cover - Wk has 4 sections
            raise ValueError(f"the metrics layout holds {MAX_SECTIONS} filter sections")
        self.data = np.zeros((n_cars, METRIC_SIZE)) if data is None else data
        if self.data.shape != (n_cars, METRIC_SIZE):
            raise ValueError(f"metrics data must have shape {(n_cars, METRIC_SIZE)}")

    def reset(self, mask: ArrayLike | None = None) -> None:
        m = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.data[m] = 0.0

    def update(
        self,
        body_acceleration: FloatArray,
        deflection: FloatArray,
        tyre_load: FloatArray,
        bump_stop: FloatArray,
        power: FloatArray,
        outside: FloatArray,
    ) -> None:
        _accumulate(
            self.sos.ravel(),
            self.sos.shape[0],
            self.data,
            np.asarray(body_acceleration, dtype=float),
            np.asarray(deflection, dtype=float),
            np.asarray(tyre_load, dtype=float),
            self.static_load,
            np.asarray(bump_stop, dtype=np.bool_),
            np.asarray(power, dtype=float),
            np.asarray(outside, dtype=float),
        )

    def result(self, i: int) -> dict[str, Any]:
        row = self.data[i]
        samples = row[M.samples]
        s = dict(zip(SUMS, row[: len(SUMS)] / max(samples, 1), strict=True))
        aw_rms = math.sqrt(s["aw2"])
        return {
            "duration": float(samples * self.dt),
            "body_acceleration_rms": math.sqrt(s["acc2"]),
            "weighted_rms": aw_rms,
            "vdv": float((row[M.aw4] * self.dt) ** 0.25),
            "comfort": comfort_label(aw_rms),
            "deflection_rms": math.sqrt(s["d2"]),
            "deflection_max": float(row[M.max_deflection]),
            "dynamic_tyre_load_rms": math.sqrt(s["tyre2"]) / float(self.static_load[i]),
            "tyre_lift_offs": int(row[M.lift_offs]),
            "bump_stop_contacts": int(row[M.contacts]),
            "coil_power_mean": s["power"],
            "out_of_domain_share": s["outside"],
            "action_clips": int(row[M.clips]),
        }


@jit
def sos_peek(sos, first, sections, data, car, z, value):
    """What :func:`sos_step` would return for ``value`` now, without advancing the states."""
    for s in range(sections):
        value = sos[first + 6 * s] * value + data[car, z + 2 * s]
    return value


@jit
def sos_step(sos, first, sections, data, car, z, value):
    """Filter one sample ``value`` through the second-order sections in ``sos`` (from
    ``first`` on, the (sections, 6) array flattened, normalised to a0 = 1 as :func:`wk_filter`
    makes them), direct form II transposed as scipy.signal.sosfilt, with the states at
    data[car, z:z + 2 sections]; returns the filtered sample."""
    for s in range(sections):
        q = first + 6 * s  # b0, b1, b2, a0 = 1, a1, a2
        b0, b1, b2, a1, a2 = sos[q], sos[q + 1], sos[q + 2], sos[q + 4], sos[q + 5]
        w = z + 2 * s
        result = b0 * value + data[car, w]
        data[car, w] = b1 * value - a1 * result + data[car, w + 1]
        data[car, w + 1] = b2 * value - a2 * result
        value = result
    return value


@jit
def wk_output(sos, first, sections, data, car, col, acc):
    """The Wk-weighted value [m/s^2] that :func:`add_sample` would give the body acceleration
    ``acc`` now, from the filter states of car ``car``, without advancing them (the same
    cascade of sections)."""
    return sos_peek(sos, first, sections, data, car, col + M.filter, acc)


@jit
def add_sample(sos, first, sections, data, car, col, acc, defl, tyre_load, static_load, bump, power,
               out):  # fmt: skip
    """Add one sample of car ``car`` to its running figures in data[car, col:col+METRIC_SIZE].

    The Wk filter is :func:`sos_step`. Lift-offs (tyre load <= 0) and bump-stop contacts
    count entries (False -> True). Compiled into the simulation core's kernels;
    :meth:`EpisodeMetrics.update` runs it over blocks of samples.
    """
    data[car, col + M.acc2] += acc * acc
    value = sos_step(sos, first, sections, data, car, col + M.filter, acc)
    aw2 = value * value
    data[car, col + M.aw2] += aw2
    data[car, col + M.aw4] += aw2 * aw2
    data[car, col + M.d2] += defl * defl
    dyn = tyre_load - static_load
    data[car, col + M.tyre2] += dyn * dyn
    data[car, col + M.power] += power
    data[car, col + M.outside] += out
    data[car, col + M.max_deflection] = max(data[car, col + M.max_deflection], abs(defl))
    lifted = tyre_load <= 0.0
    if lifted and data[car, col + M.airborne] == 0.0:
        data[car, col + M.lift_offs] += 1.0
    data[car, col + M.airborne] = 1.0 if lifted else 0.0
    if bump and data[car, col + M.in_bump] == 0.0:
        data[car, col + M.contacts] += 1.0
    data[car, col + M.in_bump] = 1.0 if bump else 0.0
    data[car, col + M.samples] += 1.0


@jit(inline="never", cache=True)  # cached: it compiles code of this file only
def _accumulate(sos, sections, data, acc, defl, tyre_load, static_load, bump, power, outside):
    """:func:`add_sample` over a block of samples (n_cars, n), in time order per car; each car's
    static load ``static_load[car]``."""
    for car in range(acc.shape[0]):
        for k in range(acc.shape[1]):
            add_sample(sos, 0, sections, data, car, 0, acc[car, k], defl[car, k],
                       tyre_load[car, k], static_load[car], bump[car, k], power[car, k],
                       outside[car, k])  # fmt: skip
