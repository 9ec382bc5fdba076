"""The neuro-fuzzy (ANFIS) MR damper model of the seed paper, and its domain strategy.

Two layers:

* :class:`AnfisNetwork` is the first-order Sugeno network of the paper, eq. (1)-(5): Gaussian
  membership functions on each input, one rule per combination of MFs (the first input's MF
  varies slowest, the last input's fastest), rule output g = p u + q du + r I + s, and the
  normalised weighted sum of the rule outputs. It works in the paper's units (mm, mm/s, A, kN).
* :class:`AnfisDamper` is the damper used in simulation: SI units, and a *domain strategy*
  that keeps the network where it was trained and extends it safely everywhere else.

The domain strategy
-------------------
The published network was trained on 25 mm sinusoids at 0.5-1.5 Hz, so its data lie on the
ring between two ellipses of the (displacement, velocity) plane: with X = 25 mm,
V_in = 2 pi 0.5 Hz X = 78.5 mm/s and V_out = 2 pi 1.5 Hz X = 235.6 mm/s,

    rho_in  = sqrt((d/X)^2 + (v/V_in)^2) >= 1   and   rho_out = sqrt((d/X)^2 + (v/V_out)^2) <= 1.

Off the ring the raw network is meaningless (hundreds of kN outside the outer ellipse, a force
at rest of -1.3 kN at 0.8 A in the middle). The damper used in simulation is therefore

* on the ring: the published network, exactly (the same floating-point operations);
* outside the outer ellipse (rho_out > 1): the network at the radial projection
  (d, v) / rho_out onto the outer ellipse, plus a viscous term c_post (v - clip(v, +-V_out))
  for the velocity beyond the trained one. c_post is the network's own post-yield slope, the
  secant of its force along d = 0 over the top quarter of the trained velocities, averaged
  over both directions and the training currents (8.6 kN s/m for the published network),
  capped at 15 kN s/m;
* inside the inner ellipse (rho_in < 1): rho_in times the network at the radial projection
  (d, v) / rho_in onto the inner ellipse, so the force falls linearly to exactly zero at rest.

Radial projections are continuous and commute with v -> -v, so the model is continuous
everywhere, bounded by the network's largest force on the outer ellipse (3.95 kN for the
published network) plus the viscous term, and exerts no force at rest. Over a closed sinusoid
at constant current the work of a static force map is the integral of F(x, v) - F(x, -v)
over x; the published network has F(x, v) > F(x, -v) for v > 0 everywhere on the ring and on
both ellipses, so every sinusoidal cycle dissipates energy. This holds for any displacement,
velocity and current in [0, 0.8] A; :meth:`AnfisDamper.domain_excess` says how far a point is
outside the ring. Currents outside [0, 0.8] A are refused: the network diverges above 0.8 A.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import called, jit
from mr_suspension_env.base.records import DAMPER
from mr_suspension_env.dampers.anfis_network import (
    FILE_FORMAT,
    FILE_VERSION,
    AnfisFileError,
    AnfisInput,
    AnfisNetwork,
)
from mr_suspension_env.dampers.base import DamperModel, FloatArray, as_finite, broadcast_inputs

__all__ = [
    "DAMPER_INPUTS",
    "FILE_FORMAT",
    "FILE_VERSION",
    "AnfisDamper",
    "AnfisFileError",
    "AnfisInput",
    "AnfisNetwork",
    "TrainedDomain",
]

#: Inputs and units an ANFIS must have to be used as a damper model.
DAMPER_INPUTS = (("displacement", "mm"), ("velocity", "mm/s"), ("current", "A"))
DAMPER_OUTPUT_UNIT = "kN"
#: Cap on the post-yield viscous slope beyond the trained velocities [N s/m].
MAX_POST_YIELD_DAMPING = 15e3


@dataclass(frozen=True)
class TrainedDomain:
    """The (displacement, velocity) ring the network was trained on: sinusoids of one amplitude.

    Training sinusoids of amplitude X and frequencies f_lo..f_hi lie between the ellipses
    (d/X)^2 + (v/V)^2 = 1 with V = 2 pi f_lo X (inner) and V = 2 pi f_hi X (outer).
    """

    amplitude: float = 0.025  # X [m]
    velocity_inner: float = 2 * math.pi * 0.5 * 0.025  # V_in [m/s], slowest training sinusoid
    velocity_outer: float = 2 * math.pi * 1.5 * 0.025  # V_out [m/s], fastest training sinusoid

    def __post_init__(self) -> None:
        if not 0 < self.velocity_inner < self.velocity_outer or self.amplitude <= 0:
            raise ValueError(
                f"need amplitude > 0 and 0 < velocity_inner < velocity_outer; got {self}"
            )

    @classmethod
    def from_sinusoids(cls, amplitude_mm: float, frequency_hz: Sequence[float]) -> TrainedDomain:
        x = amplitude_mm / 1e3
        lo, hi = frequency_hz
        return cls(x, 2 * math.pi * lo * x, 2 * math.pi * hi * x)

    def radii(self, d: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Elliptic radii (rho_in, rho_out) of (d [m], v [m/s]); ring: rho_in >= 1 >= rho_out."""
        s = d / self.amplitude
        return np.hypot(s, v / self.velocity_inner), np.hypot(s, v / self.velocity_outer)


class AnfisDamper(DamperModel):
    """The ANFIS MR damper with the domain strategy of this module (SI units).

    Args:
        network: a 3-input network on displacement [mm], velocity [mm/s], current [A] -> kN.
        domain: the ring of (d, v) the network was trained on.
        post_yield_damping: viscous slope [N s/m] beyond the trained velocity; ``None``
            derives it from the network (see the module docstring).
        current_range: training range of the coil current [A].
    """

    name = "anfis"

    def __init__(
        self,
        network: AnfisNetwork,
        domain: TrainedDomain | None = None,
        post_yield_damping: float | None = None,
        current_range: tuple[float, float] = (0.0, 0.8),
    ) -> None:
        got = tuple((i.name, i.unit) for i in network.inputs)
        if got != DAMPER_INPUTS or network.output_unit != DAMPER_OUTPUT_UNIT:
            raise AnfisFileError(
                f"a damper ANFIS needs inputs {DAMPER_INPUTS} and output in "
                f"{DAMPER_OUTPUT_UNIT}; got {got} -> {network.output_unit}"
            )
        lo, hi = (float(c) for c in current_range)
        if not 0 <= lo < hi:
            raise ValueError(f"current_range must satisfy 0 <= lo < hi; got {current_range}")
        self.network = network
        self.domain = domain or TrainedDomain()
        self.current_range = (lo, hi)
        if post_yield_damping is None:
            post_yield_damping = self._network_post_yield_slope()
        if not 0 <= post_yield_damping <= MAX_POST_YIELD_DAMPING:
            raise ValueError(
                f"post_yield_damping must lie in [0, {MAX_POST_YIELD_DAMPING}] N s/m; "
                f"got {post_yield_damping}"
            )
        self.post_yield_damping = float(post_yield_damping)

    # ------------------------------------------------------------------------ constructors
    @classmethod
    def from_paper(cls, **kwargs: Any) -> AnfisDamper:
        """The damper with the published parameters (Tables 1 and 2 of the seed paper)."""
        text = resources.files("mr_suspension_env.dampers").joinpath("data/anfis_paper.json")
        return cls.from_dict(json.loads(text.read_text()), "anfis_paper.json", **kwargs)

    @classmethod
    def from_file(cls, path: str | Path, **kwargs: Any) -> AnfisDamper:
        """Load a parameter file (the package's own layout, see ``data/anfis_paper.json``)."""
        path = Path(path).expanduser()
        try:
            document = json.loads(path.read_text())
        except json.JSONDecodeError as error:
            raise AnfisFileError(f"{path}: not valid JSON ({error})") from None
        return cls.from_dict(document, str(path), **kwargs)

    @classmethod
    def from_dict(
        cls, document: Mapping[str, Any], source: str = "ANFIS parameters", **kwargs: Any
    ) -> AnfisDamper:
        network = AnfisNetwork.from_dict(document, source)
        domain = document.get("training_domain")
        if domain is not None:
            try:
                amplitude = float(domain["amplitude_mm"])
                frequencies = [float(f) for f in domain["frequency_hz"]]
                kwargs.setdefault("domain", TrainedDomain.from_sinusoids(amplitude, frequencies))
                kwargs.setdefault("current_range", tuple(float(c) for c in domain["current_a"]))
            except (KeyError, TypeError, ValueError) as error:
                raise AnfisFileError(
                    f"{source}: 'training_domain' needs 'amplitude_mm', 'frequency_hz' [lo, hi] "
                    f"and 'current_a' [lo, hi] ({error})"
                ) from None
        try:
            return cls(network, **kwargs)
        except ValueError as error:
            raise AnfisFileError(f"{source}: {error}") from None

    # --------------------------------------------------------------------------- the model
    def network_force(
        self, displacement_mm: ArrayLike, velocity_mm_s: ArrayLike, current_a: ArrayLike
    ) -> FloatArray:
        """The raw published network, eq. (5), in the paper's units: mm, mm/s, A -> kN.

        No domain handling and no range check: this is the network as printed.
        """
        return self.network(displacement_mm, velocity_mm_s, current_a)

    def domain_excess(self, displacement: ArrayLike, velocity: ArrayLike) -> FloatArray:
        """Distance of (d [m], v [m/s]) from the training ring, in elliptic radius (0 on it).

        ``rho_out - 1`` outside the fastest training ellipse (0.5 = half as far again), and
        ``1 - rho_in`` inside the slowest one (1 at rest).
        """
        d, v = broadcast_inputs(
            displacement=as_finite("displacement", displacement),
            velocity=as_finite("velocity", velocity),
        )
        rho_in, rho_out = self.domain.radii(d, v)
        return np.maximum(rho_out - 1.0, 0.0) + np.maximum(1.0 - rho_in, 0.0)

    def outside_domain(self, displacement: ArrayLike, velocity: ArrayLike) -> FloatArray:
        """True where (d, v) lies outside the training ellipse, where the raw network blows up."""
        d, v = broadcast_inputs(
            displacement=as_finite("displacement", displacement),
            velocity=as_finite("velocity", velocity),
        )
        return self.domain.radii(d, v)[1] > 1.0

    def _force(self, d: FloatArray, v: FloatArray, i: FloatArray, z: FloatArray) -> FloatArray:
        rho_in, rho_out = self.domain.radii(d, v)
        inner = rho_in < 1.0
        # Radial projection onto the ring: divide by rho_out outside, by rho_in inside.
        scale = np.where(rho_out > 1.0, rho_out, 1.0)
        scale = np.where(inner & (rho_in > 0.0), rho_in, scale)
        force = 1e3 * self.network(1e3 * d / scale, 1e3 * v / scale, i)
        force = np.where(inner, rho_in * force, force)
        v_max = self.domain.velocity_outer
        return force + self.post_yield_damping * (v - np.clip(v, -v_max, v_max))

    def passivity_margin(self, angles: int = 361, radii: int = 11, currents: int = 17) -> float:
        """Smallest (F(d, v) - F(d, -v)) / (2 v) [N s/m], v > 0, over the closed training ring.

        The least effective damping of the odd part of the force. Positive means every
        sinusoidal cycle at constant current dissipates, anywhere: off the ring the model
        inherits the odd part of the ring's boundaries, scaled by rho > 0 (module docstring).
        Check it for a trained network; ``mr-suspension fit-anfis`` prints it.
        """
        theta = np.linspace(0.0, math.pi, angles)[1:-1, None, None]
        peak = np.linspace(self.domain.velocity_inner, self.domain.velocity_outer, radii)
        d = 1e3 * self.domain.amplitude * np.cos(theta)
        v = 1e3 * peak[None, :, None] * np.sin(theta)
        i = np.linspace(*self.current_range, currents)
        odd = self.network(d, v, i) - self.network(d, -v, i)  # kN
        return 1e6 * float(np.min(odd / (2 * v)))  # kN/(mm/s) -> N s/m

    def _network_post_yield_slope(self) -> float:
        """Secant slope [N s/m] of the network along d = 0 over the top quarter of trained v."""
        lo, hi = self.current_range
        currents = np.linspace(lo, hi, 9)
        v_hi = 1e3 * self.domain.velocity_outer
        v_lo = v_hi - 0.25 * (v_hi - 1e3 * self.domain.velocity_inner)
        rise = self.network(0.0, v_hi, currents) - self.network(0.0, v_lo, currents)
        fall = self.network(0.0, -v_lo, currents) - self.network(0.0, -v_hi, currents)
        slope = 1e6 * float(np.mean(rise + fall) / 2) / (v_hi - v_lo)  # kN/(mm/s) -> N s/m
        return min(max(slope, 0.0), MAX_POST_YIELD_DAMPING)

    def __repr__(self) -> str:
        return (
            f"AnfisDamper({self.network.n_rules} rules, domain={self.domain}, "
            f"post_yield_damping={self.post_yield_damping:.1f} N s/m)"
        )


# ------------------------------------------------------------------ the kernel form
# (the interface described in mr_suspension_env.dampers.forms)
#
# With rule weights w_abc = e0_a e1_b e2_c (memberships of displacement, velocity, current),
# the network's output sum_abc w (u P + du Q + i R + S) / sum_abc w factors as
# (u e0.P'.e1 + du e0.Q'.e1 + e0.T'.e1) / (sum e0 sum e1 sum e2), with the rules contracted
# over the current once per current value (prepare): P'_ab = sum_c e2_c P_abc, Q'_ab likewise,
# T'_ab = sum_c e2_c (i R_abc + S_abc). Scratch: e0 (n0), e1 (n1), sum e2, P', Q', T', e2.
HEAD = 8  # n0, n1, n2, 1/amplitude, 1/v_inner, 1/v_outer, v_outer, post-yield damping


def pack(damper: AnfisDamper) -> tuple[np.ndarray, int]:
    net, dom = damper.network, damper.domain
    sizes = [len(x.center) for x in net.inputs]
    head = [
        *sizes,
        1.0 / dom.amplitude,
        1.0 / dom.velocity_inner,
        1.0 / dom.velocity_outer,
        dom.velocity_outer,
        damper.post_yield_damping,
    ]
    mfs = [np.r_[x.center, 1.0 / (2.0 * np.asarray(x.sigma) ** 2)] for x in net.inputs]
    # consequents (rules, 4), rule index (a n1 + b) n2 + c, as (4, n2, n0 n1)
    pairs = sizes[0] * sizes[1]
    coef = np.asarray(net.consequents).T.reshape(4, pairs, sizes[2]).transpose(0, 2, 1)
    scratch = sizes[0] + sizes[1] + 1 + 3 * pairs + sizes[2]
    return np.concatenate([head, *mfs, coef.ravel()]), scratch


#: The published network's MF counts, compiled in as constants so that LLVM can unroll and
#: vectorise the loops over them; any other network's counts are read at run time.
PUBLISHED_SIZES = (5, 6, 3)


#: Smallest sum of one input's memberships taken as it is: below it the memberships are taken
#: again relative to the largest one (the network's output, a ratio, is the same), so that the
#: product of the three sums in the output's denominator cannot underflow.
TINY_COVER = 1e-100


@jit(fastmath=True)
def _memberships(p, sc, x, at, count, base):
    """sc[at:at+count] = Gaussian memberships of x (the MF parameters at p[base:]); returns
    their sum. Far from every centre they are taken relative to the closest one."""
    total = 0.0
    for m in range(count):
        sc[at + m] = math.exp(-((x - p[base + m]) ** 2) * p[base + count + m])
        total += sc[at + m]
    if total >= TINY_COVER:
        return total
    top = -np.inf
    for m in range(count):
        top = max(top, -((x - p[base + m]) ** 2) * p[base + count + m])
    total = 0.0
    for m in range(count):
        sc[at + m] = math.exp(-((x - p[base + m]) ** 2) * p[base + count + m] - top)
        total += sc[at + m]
    return total


@jit(fastmath=True)
def _prepare_sized(p, sc, i, n0, n1, n2):
    pairs = n0 * n1
    base = DAMPER + HEAD + 2 * (n0 + n1)  # the current's MFs
    cp = base + 2 * n2  # the consequents P, Q, R, S, each (n2, pairs)
    out = n0 + n1 + 1
    weights = out + 3 * pairs  # the current's memberships
    sc[n0 + n1] = _memberships(p, sc, i, weights, n2, base)
    for ab in range(3 * pairs):
        sc[out + ab] = 0.0
    for c in range(n2):
        w = sc[weights + c]
        q = cp + c * pairs
        for ab in range(pairs):
            sc[out + ab] += w * p[q + ab]
            sc[out + pairs + ab] += w * p[q + n2 * pairs + ab]
            sc[out + 2 * pairs + ab] += w * (
                i * p[q + 2 * n2 * pairs + ab] + p[q + 3 * n2 * pairs + ab]
            )


@jit(fastmath=True)
def _force_sized(p, sc, d, v, n0, n1):
    """The network with the domain strategy of AnfisDamper (module docstring)."""
    o = DAMPER
    sd = d * p[o + 3]
    s_in = v * p[o + 4]
    s_out = v * p[o + 5]
    rho_in = math.sqrt(sd * sd + s_in * s_in)
    rho_out = math.sqrt(sd * sd + s_out * s_out)
    inner = rho_in < 1.0
    scale = rho_out if rho_out > 1.0 else 1.0
    if inner and rho_in > 0.0:
        scale = rho_in
    u = 1e3 * d / scale  # mm and mm/s at the radial projection onto the ring
    du = 1e3 * v / scale
    s0 = _memberships(p, sc, u, 0, n0, o + HEAD)
    s1 = _memberships(p, sc, du, n0, n1, o + HEAD + 2 * n0)
    pairs = n0 * n1
    total_p = 0.0
    total_q = 0.0
    total_t = 0.0
    for a in range(n0):
        row = n0 + n1 + 1 + a * n1
        rp = 0.0
        rq = 0.0
        rt = 0.0
        for b in range(n1):
            w = sc[n0 + b]
            rp += sc[row + b] * w
            rq += sc[row + pairs + b] * w
            rt += sc[row + 2 * pairs + b] * w
        total_p += sc[a] * rp
        total_q += sc[a] * rq
        total_t += sc[a] * rt
    force = (u * total_p + du * total_q + total_t) * 1e3 / (s0 * s1 * sc[n0 + n1])
    if inner:
        force *= rho_in
    v_out = p[o + 6]
    post_yield = p[o + 7] * (v - min(max(v, -v_out), v_out))
    excess = max(rho_out - 1.0, 0.0) + max(1.0 - rho_in, 0.0)
    return force + post_yield, rho_out > 1.0, excess


# The published network's sizes and any other sizes as two compiled functions each, called
# (not inlined) from the kernels: inlining them at every RK4 stage multiplies the compile time.
@called
def _prepare_published(p, sc, i):
    _prepare_sized(p, sc, i, PUBLISHED_SIZES[0], PUBLISHED_SIZES[1], PUBLISHED_SIZES[2])


@called
def _prepare_any(p, sc, i):
    _prepare_sized(p, sc, i, int(p[DAMPER]), int(p[DAMPER + 1]), int(p[DAMPER + 2]))


@called
def _force_published(p, sc, d, v):
    return _force_sized(p, sc, d, v, PUBLISHED_SIZES[0], PUBLISHED_SIZES[1])


@called
def _force_any(p, sc, d, v):
    return _force_sized(p, sc, d, v, int(p[DAMPER]), int(p[DAMPER + 1]))


@jit
def _published(p):
    return (int(p[DAMPER]), int(p[DAMPER + 1]), int(p[DAMPER + 2])) == PUBLISHED_SIZES


@jit
def prepare(p, sc, i):
    if _published(p):
        _prepare_published(p, sc, i)
    else:
        _prepare_any(p, sc, i)


@jit
def force(p, sc, d, v, z, rate):
    return _force_published(p, sc, d, v) if _published(p) else _force_any(p, sc, d, v)


@jit
def stiffness(p, sc, d, v):
    return 0.0
