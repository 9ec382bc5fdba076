"""The modified LuGre MR damper model of the seed paper, eq. (6)-(7).

    F = A dz/dt + B z + C sgn(v) |v|^alpha,        dz/dt = v - a0 |v| z,

with each parameter a cubic polynomial of the coil current i (Table 3). The internal state z
is integrated by whoever simulates the damper; this class exposes its derivative.

Units. The paper does not state the units of Table 3; this module reads every coefficient in
the units of the paper's ANFIS: displacement and z in mm, velocity in mm/s, force in kN, so A
is in kN s/mm, B in kN/mm, C in kN (mm/s)^-alpha and a0 in 1/mm. The public API is SI as
everywhere else: the state z is stored in metres.

Two parameter sets ship with the package:

* :meth:`LuGreDamper.from_paper`: Table 3 as printed. Its a0 = 1.6e-15 /mm makes z a pure
  integrator of the velocity (z = displacement), so the model has no real hysteresis and a
  spring term B x of 5.4 kN at 25 mm and 0 A. In this unit reading its relative error against
  the ANFIS loops is 420-1090 %, far from the paper's 6-17 % (Table 4; printed by
  ``experiments/reproduce_paper.py``). It is kept to document the table, not for simulation.
* :meth:`LuGreDamper.identified`: parameters identified again the way the paper did it
  (``experiments/identify_lugre.py``): a least-squares fit to the 1.00 Hz, 25 mm loop at each
  current from 0 to 0.8 A in 0.1 A steps, with the published ANFIS standing in for the
  measurements it was validated on, then a cubic polynomial in current per parameter, refined
  jointly on the same loops so that it stays physical and keeps the MR effect.

Physics. With A, B, C >= 0 and a0 > 0 over the current range (checked on load), the set
|z| <= 1/a0 is invariant, dz/dt has the sign of v there, and B z^2 / 2 is a storage function:
B z v = d(B z^2/2)/dt + B a0 |v| z^2. So at constant current the model dissipates energy over
every closed cycle, its force is bounded by 2 A |v| + B / a0 + C |v|^alpha, and a damper at
rest from its initial state z = 0 exerts no force. After motion stops, B z remains, as the
friction of a real MR damper holds a force at rest.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mr_suspension_env.base.jit import jit
from mr_suspension_env.base.records import DAMPER, offsets
from mr_suspension_env.dampers.base import DamperModel, FloatArray, as_finite, pack_record

FILE_FORMAT = "mr_suspension_env.lugre"
FILE_VERSION = 1
PARAMETERS = ("A", "B", "C", "alpha", "a0")
UNITS = {"displacement": "mm", "velocity": "mm/s", "force": "kN", "current": "A"}


#: The damper's block of the core's parameter vector (from DAMPER): for each parameter its
#: cubic in the current [A], the coefficients laid out as :data:`CUBIC`; paper units.
LUGRE, LUGRE_SIZE = offsets("LuGreParams", *((name, 4) for name in PARAMETERS))
#: A cubic's coefficients within its parameter's block: c3 i^3 + c2 i^2 + c1 i + c0.
CUBIC = offsets("Cubic", ("c3", 1), ("c2", 1), ("c1", 1), ("c0", 1))[0]
#: The kernel form's scratch: the parameters at the present current (written by ``prepare``).
SCRATCH, SCRATCH_SIZE = offsets("LuGreScratch", *((name, 1) for name in PARAMETERS))


# One definition of each formula, in the paper's units (mm, mm/s, kN, A): scalar functions of
# arithmetic and numpy ufuncs only, compiled into the kernels and run on numpy arrays by the
# numpy interface through ``.py_func``.
@jit
def cubic(c3, c2, c1, c0, i):
    """c3 i^3 + c2 i^2 + c1 i + c0 by Horner's rule: a parameter at the current i [A]."""
    return ((c3 * i + c2) * i + c1) * i + c0


@jit
def state_rate(a0, v, z):
    """Eq. (7): dz/dt [mm/s] from v [mm/s], z [mm] and a0 [1/mm]."""
    return v - a0 * np.abs(v) * z


@jit
def friction_force(a, b, c, alpha, v, z, z_dot):
    """Eq. (6): F [kN] from v [mm/s], z [mm] and its rate z_dot [mm/s] (:func:`state_rate`),
    with A [kN s/mm], B [kN/mm], C [kN (mm/s)^-alpha] and alpha."""
    return a * z_dot + b * z + c * np.sign(v) * np.abs(v) ** alpha


@jit
def sliding_z(a0, v):
    """The state z [m] of steady motion at v [any unit], where eq. (7) gives dz/dt = 0:
    sgn(v) / a0 (0 at rest), from a0 [1/mm]."""
    return 1e-3 * np.sign(v) / a0


@jit
def rate_stiffness(a0, v):
    """|d(dz/dt)/dz| = a0 |v| [1/s] from a0 [1/mm] and v [mm/s]."""
    return a0 * np.abs(v)


def lugre_force(par: Mapping[str, FloatArray], v: FloatArray, z: FloatArray) -> FloatArray:
    """Eq. (6) in the paper's units: F [kN] from v [mm/s] and z [mm] (numpy arrays)."""
    z_dot = lugre_state_rate(par, v, z)
    return friction_force.py_func(par["A"], par["B"], par["C"], par["alpha"], v, z, z_dot)


def lugre_state_rate(par: Mapping[str, FloatArray], v: FloatArray, z: FloatArray) -> FloatArray:
    """Eq. (7) in the paper's units: dz/dt [mm/s] from v [mm/s] and z [mm] (numpy arrays)."""
    return state_rate.py_func(par["a0"], v, z)


def orbit_state(a0: ArrayLike, d: FloatArray, v: FloatArray, amplitude: float) -> FloatArray:
    """z [mm] on the periodic orbit of a centred sinusoid of ``amplitude`` [mm], exactly.

    dz/dx = 1 - a0 sgn(v) z does not depend on the rate, so each stroke has a closed form;
    the orbit turns at z = +-tanh(a0 X)/a0 at d = +-X. Points with v >= 0 [any unit] are on
    the extension stroke. ``a0`` [1/mm] broadcasts against ``d`` [mm] and ``v``.
    """
    a0 = np.asarray(a0, dtype=float)
    z_turn = np.tanh(a0 * amplitude) / a0
    up = v >= 0
    travel = np.where(up, d + amplitude, amplitude - d)
    decay = np.exp(-a0 * travel)
    return np.where(up, -1.0, 1.0) * (z_turn * decay + np.expm1(-a0 * travel) / a0)


class LuGreFileError(ValueError):
    """A LuGre parameter file (or dict) that is corrupt, incomplete or unphysical."""


class LuGreDamper(DamperModel):
    """Modified LuGre damper with cubic-in-current parameters (paper units, see module doc).

    Args:
        polynomials: for each of ``A, B, C, alpha, a0`` the coefficients (c3, c2, c1, c0) of
            c3 i^3 + c2 i^2 + c1 i + c0, in the paper's units.
        current_range: the currents [A] the polynomials were fitted on.
        require_physical: check that A, B, C >= 0, a0 > 0 and 0 < alpha <= 2 over the whole
            current range (the conditions for a bounded, passive model).
    """

    name = "lugre"
    state_size = 1

    def __init__(
        self,
        polynomials: Mapping[str, Sequence[float]],
        current_range: tuple[float, float] = (0.0, 0.8),
        require_physical: bool = True,
    ) -> None:
        missing = [p for p in PARAMETERS if p not in polynomials]
        extra = [p for p in polynomials if p not in PARAMETERS]
        if missing or extra:
            raise LuGreFileError(
                f"LuGre polynomials need exactly {PARAMETERS}; missing {missing}, unknown {extra}"
            )
        coefficients = {}
        for p in PARAMETERS:
            c = as_finite(f"polynomial {p}", polynomials[p])
            if c.shape != (4,):
                raise LuGreFileError(
                    f"polynomial {p} needs 4 coefficients (c3, c2, c1, c0); got {c}"
                )
            coefficients[p] = c
        self.polynomials = coefficients
        self.current_range = (float(current_range[0]), float(current_range[1]))
        if require_physical:
            grid = np.linspace(*self.current_range, 161)
            values = self.parameters(grid)
            bad = [p for p in ("A", "B", "C") if np.any(values[p] < 0)]
            if np.any(values["a0"] <= 0):
                bad.append("a0")
            if np.any((values["alpha"] <= 0) | (values["alpha"] > 2)):
                bad.append("alpha")
            if bad:
                raise LuGreFileError(
                    f"LuGre parameters {bad} leave the physical range (A, B, C >= 0, a0 > 0, "
                    f"0 < alpha <= 2) somewhere in {self.current_range} A"
                )

    # ------------------------------------------------------------------------ constructors
    @classmethod
    def from_paper(cls) -> LuGreDamper:
        """Table 3 as printed (see the module docstring: it does not reproduce the paper)."""
        return cls._from_package("lugre_paper.json")

    @classmethod
    def identified(cls) -> LuGreDamper:
        """Parameters identified again as the paper did (``experiments/identify_lugre.py``)."""
        return cls._from_package("lugre_identified.json")

    @classmethod
    def _from_package(cls, filename: str) -> LuGreDamper:
        text = resources.files("mr_suspension_env.dampers").joinpath(f"data/{filename}").read_text()
        return cls.from_dict(json.loads(text), filename)

    @classmethod
    def from_file(cls, path: str | Path) -> LuGreDamper:
        path = Path(path).expanduser()
        try:
            document = json.loads(path.read_text())
        except json.JSONDecodeError as error:
            raise LuGreFileError(f"{path}: not valid JSON ({error})") from None
        return cls.from_dict(document, str(path))

    @classmethod
    def from_dict(
        cls, document: Mapping[str, Any], source: str = "LuGre parameters"
    ) -> LuGreDamper:
        if not isinstance(document, Mapping) or document.get("format") != FILE_FORMAT:
            raise LuGreFileError(f"{source}: 'format' must be {FILE_FORMAT!r}")
        if document.get("version") != FILE_VERSION:
            raise LuGreFileError(f"{source}: 'version' must be {FILE_VERSION}")
        if document.get("units") != UNITS:
            raise LuGreFileError(f"{source}: 'units' must be {UNITS}; got {document.get('units')}")
        try:
            return cls(
                document["polynomials"],
                tuple(document.get("current_range", (0.0, 0.8))),
                require_physical=document.get("require_physical", True),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise LuGreFileError(f"{source}: {error}") from None

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FILE_FORMAT,
            "version": FILE_VERSION,
            "units": dict(UNITS),
            "current_range": list(self.current_range),
            "polynomials": {p: c.tolist() for p, c in self.polynomials.items()},
        }

    # --------------------------------------------------------------------------- the model
    def parameters(self, current: ArrayLike) -> dict[str, FloatArray]:
        """A, B, C, alpha, a0 at ``current`` [A], in the paper's units."""
        i = np.asarray(current, dtype=float)
        return {p: cubic.py_func(*c, i) for p, c in self.polynomials.items()}

    def _force(self, d: FloatArray, v: FloatArray, i: FloatArray, z: FloatArray) -> FloatArray:
        return 1e3 * lugre_force(self.parameters(i), 1e3 * v, 1e3 * z[..., 0])

    def _state_derivative(
        self, d: FloatArray, v: FloatArray, i: FloatArray, z: FloatArray
    ) -> FloatArray:
        return (1e-3 * lugre_state_rate(self.parameters(i), 1e3 * v, 1e3 * z[..., 0]))[..., None]

    def state_stiffness(self, d: FloatArray, v: FloatArray, i: FloatArray) -> FloatArray:
        """|d(dz/dt)/dz| = a0 |v| [1/s] (a0 in 1/mm, v in mm/s)."""
        return rate_stiffness.py_func(self.parameters(i)["a0"], 1e3 * v)

    def sliding_state(self, velocity: ArrayLike, current: ArrayLike) -> FloatArray:
        """z = sgn(v) / a0 [m], where dz/dt = 0 while moving at v (0 at rest)."""
        v = np.asarray(velocity, dtype=float)
        a0 = self.parameters(current)["a0"]
        return sliding_z.py_func(a0, v)[..., None]

    def steady_state(
        self, displacement: ArrayLike, velocity: ArrayLike, amplitude: float, current: ArrayLike
    ) -> FloatArray:
        """The state [m] on the periodic orbit of the sinusoid of ``amplitude`` [m], exactly.

        See :func:`orbit_state`; returns shape ``broadcast(d, v, current).shape + (1,)``.
        """
        d = as_finite("displacement", displacement)
        v = as_finite("velocity", velocity)
        a0 = self.parameters(self.check_current(current))["a0"]
        return (1e-3 * orbit_state(a0, 1e3 * d, v, 1e3 * float(amplitude)))[..., None]

    def __repr__(self) -> str:
        return f"LuGreDamper(current_range={self.current_range})"


# ------------------------------------------------------------------ the kernel form
# (the interface described in mr_suspension_env.dampers.forms); paper units
# (kN, mm, mm/s) inside, SI outside; the state z [m] at sc[z], its rate to sc[rate]
def pack(damper: LuGreDamper) -> tuple[np.ndarray, int]:
    return pack_record(LUGRE, LUGRE_SIZE, **damper.polynomials), SCRATCH_SIZE


@jit
def _at_current(p, block, i):
    """The parameter whose cubic starts at p[block], at the current i [A]."""
    return cubic(p[block + CUBIC.c3], p[block + CUBIC.c2], p[block + CUBIC.c1],
                 p[block + CUBIC.c0], i)  # fmt: skip


@jit
def prepare(p, sc, i):
    """A, B, C, alpha, a0 at the current i [A] into the scratch."""
    sc[SCRATCH.A] = _at_current(p, DAMPER + LUGRE.A, i)
    sc[SCRATCH.B] = _at_current(p, DAMPER + LUGRE.B, i)
    sc[SCRATCH.C] = _at_current(p, DAMPER + LUGRE.C, i)
    sc[SCRATCH.alpha] = _at_current(p, DAMPER + LUGRE.alpha, i)
    sc[SCRATCH.a0] = _at_current(p, DAMPER + LUGRE.a0, i)


@jit
def force(p, sc, d, v, z, rate):
    """Eq. (6) [N] at v [m/s] with the state z [m] at sc[z]; eq. (7) [m/s] to sc[rate]."""
    v_mm = 1e3 * v
    z_mm = 1e3 * sc[z]
    z_dot = state_rate(sc[SCRATCH.a0], v_mm, z_mm)
    sc[rate] = 1e-3 * z_dot
    f = friction_force(sc[SCRATCH.A], sc[SCRATCH.B], sc[SCRATCH.C], sc[SCRATCH.alpha], v_mm,
                       z_mm, z_dot)  # fmt: skip
    return 1e3 * f, False, 0.0


@jit
def sliding(p, sc, v, z):
    """The state of steady motion at v [m/s] (LuGreDamper.sliding_state) to sc[z]."""
    sc[z] = sliding_z(sc[SCRATCH.a0], v)


@jit
def stiffness(p, sc, d, v):
    """a0 |v| [1/s] (see LuGreDamper.state_stiffness)."""
    return rate_stiffness(sc[SCRATCH.a0], 1e3 * v)
