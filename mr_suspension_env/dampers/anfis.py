"""The neuro-fuzzy (ANFIS) MR damper model of the seed paper, and its domain strategy.

Two layers:

* :class:`AnfisNetwork` (:mod:`~mr_suspension_env.dampers.anfis_network`) is the first-order
  Sugeno network of the paper, eq. (1)-(5): Gaussian membership functions on each input, one
  rule per combination of MFs (the first input's MF varies slowest, the last input's fastest),
  rule output g = p u + q du + r I + s, and the normalised weighted sum of the rule outputs.
  It works in the paper's units (mm, mm/s, A, kN) and evaluates the raw network in numpy
  (:meth:`AnfisDamper.network_force`, and what the damper derives from it).
* :class:`AnfisDamper` is the damper used in simulation: SI units, and a *domain strategy*
  that keeps the network where it was trained and extends it safely everywhere else. Its
  force has one definition, the compiled kernel form
  (:mod:`~mr_suspension_env.dampers.anfis_form`, with the strategy's formulas in
  :mod:`~mr_suspension_env.dampers.anfis_domain`), which the simulation core inlines and the
  numpy interface runs over arrays.

The domain strategy
-------------------
The published network was trained on 25 mm sinusoids at 0.5-1.5 Hz, so its data lie on the
ring between two ellipses of the (displacement, velocity) plane: with X = 25 mm,
V_in = 2 pi 0.5 Hz X = 78.5 mm/s and V_out = 2 pi 1.5 Hz X = 235.6 mm/s,

    rho_in  = sqrt((d/X)^2 + (v/V_in)^2) >= 1   and   rho_out = sqrt((d/X)^2 + (v/V_out)^2) <= 1.

Off the ring the raw network is meaningless (hundreds of kN outside the outer ellipse, a force
at rest of -1.3 kN at 0.8 A in the middle). The damper used in simulation is therefore

* on the ring: the published network (the kernel form's factorised evaluation, equal to
  :class:`AnfisNetwork`'s to rounding);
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
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import compile_announced
from mr_suspension_env.dampers import anfis_form
from mr_suspension_env.dampers.anfis_domain import TrainedDomain, beyond_ring, ring_excess
from mr_suspension_env.dampers.anfis_network import (
    FILE_FORMAT,
    FILE_VERSION,
    AnfisFileError,
    AnfisInput,
    AnfisNetwork,
)
from mr_suspension_env.dampers.base import (
    DamperModel,
    FloatArray,
    as_finite,
    broadcast_inputs,
    parameter_vector,
)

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
        return ring_excess.py_func(*self.domain.radii(d, v))

    def outside_domain(self, displacement: ArrayLike, velocity: ArrayLike) -> FloatArray:
        """True where (d, v) lies outside the training ellipse, where the raw network blows up."""
        d, v = broadcast_inputs(
            displacement=as_finite("displacement", displacement),
            velocity=as_finite("velocity", velocity),
        )
        return beyond_ring.py_func(self.domain.radii(d, v)[1])

    def _force(self, d: FloatArray, v: FloatArray, i: FloatArray, z: FloatArray) -> FloatArray:
        """The kernel form's force (:func:`mr_suspension_env.dampers.anfis_form.forces_at`),
        the code the simulation runs."""
        params, scratch = anfis_form.pack(self)
        shape, out = d.shape, np.empty(d.size)
        d, v, i = (np.ascontiguousarray(a, dtype=float).ravel() for a in (d, v, i))
        compile_announced(
            anfis_form.forces_at, parameter_vector(params), np.zeros(scratch), d, v, i, out
        )
        return out.reshape(shape)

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
