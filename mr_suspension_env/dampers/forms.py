"""The damper models by name (:func:`make_damper`), and which damper classes the simulation core
compiles and where their kernel forms live.

A kernel form is a module beside the damper's numpy interface that defines (see
:mod:`mr_suspension_env.dampers.base`, "Compiled form"):

* ``pack(damper) -> (params, scratch)``: the damper's parameters as a float64 array, which
  the core places at :data:`mr_suspension_env.base.records.DAMPER` of its parameter vector
  ``p``, and the number of scratch entries the functions below need;
* ``prepare(p, sc, i)``: store what depends on the current i [A] only in the scratch ``sc``;
* ``force(p, sc, d, v, z, rate) -> (force [N], outside, excess)`` at damper displacement d [m]
  and velocity v [m/s], with the damper's internal states at ``sc[z:z+k]`` (``z`` an offset
  into the scratch row) and their rates to be written to ``sc[rate:rate+k]``; ``outside``
  (bool) and ``excess`` describe the model's trusted domain;
* ``stiffness(p, sc, d, v) -> float``: a bound [1/s] on d(rate)/d(state), for the step
  refinement (0 for models without states);
* ``sliding(p, sc, v, z)``: the internal states of steady motion at velocity v [m/s] (the
  numpy interface's ``sliding_state``) to ``sc[z:z+k]``, after ``prepare``; what the inverse
  model assumes when a controller does not know the states (nothing for models without).

All five use only what numba compiles in nopython mode (the four functions decorated with
:func:`mr_suspension_env.base.jit.jit`). Forms are looked up by the damper's exact class: a
subclass may change the force, so it registers its own form.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from types import ModuleType
from typing import Any

from mr_suspension_env.base.resolver import resolve
from mr_suspension_env.dampers.anfis import AnfisDamper
from mr_suspension_env.dampers.base import COIL_RANGE, DamperModel
from mr_suspension_env.dampers.linear import LinearDamper
from mr_suspension_env.dampers.lugre import LuGreDamper

#: The compiled functions of a kernel form, as the kernels import them.
FUNCTIONS = ("force", "prepare", "sliding", "stiffness")

#: Damper class -> the module of its kernel form.
COMPILED_FORMS: dict[type, str] = {
    AnfisDamper: "mr_suspension_env.dampers.anfis_form",
    LuGreDamper: "mr_suspension_env.dampers.lugre",
    LinearDamper: "mr_suspension_env.dampers.linear",
}


def register_compiled_form(damper_class: type, module: str) -> None:
    """Let the simulation core run ``damper_class`` with the kernel form in ``module``."""
    if not (isinstance(damper_class, type) and issubclass(damper_class, DamperModel)):
        raise TypeError(f"expected a DamperModel subclass; got {damper_class!r}")
    form = importlib.import_module(module)
    missing = [f for f in ("pack", *FUNCTIONS) if not hasattr(form, f)]
    if missing:
        raise TypeError(f"{module} is not a kernel form: it lacks {missing}")
    COMPILED_FORMS[damper_class] = module


def compiled_form(damper: DamperModel) -> ModuleType:
    """The kernel form module of ``damper``, or TypeError saying how to add one."""
    module = COMPILED_FORMS.get(type(damper))
    if module is None:
        raise TypeError(
            f"{type(damper).__name__} has no compiled form, so the simulation core cannot run "
            "it; write one (mr_suspension_env.dampers.forms says what it defines) and register "
            f"it with register_compiled_form({type(damper).__name__}, 'your.module'). Compiled: "
            f"{sorted(c.__name__ for c in COMPILED_FORMS)}"
        )
    return importlib.import_module(module)


def form_name(damper: DamperModel) -> str:
    """The module name of ``damper``'s kernel form (compiled_form's error if it has none)."""
    return compiled_form(damper).__name__


_FACTORIES: dict[str, Any] = {
    "anfis": AnfisDamper.from_paper,
    "lugre": LuGreDamper.identified,
    "lugre-paper": LuGreDamper.from_paper,
    "linear": LinearDamper,
}

#: The names :func:`make_damper` takes besides a parameter file.
BUILT_IN = tuple(_FACTORIES)

#: The damper class of each parameter file format (the file's "format" entry).
_FILE_FORMATS: dict[str, Any] = {
    "mr_suspension_env.anfis": AnfisDamper.from_file,
    "mr_suspension_env.lugre": LuGreDamper.from_file,
}


def make_damper(name: str | DamperModel, **params: Any) -> DamperModel:
    """Resolve a damper by short name or parameter file (or pass an instance through).

    ``"anfis"``: :meth:`AnfisDamper.from_paper`; ``"lugre"``: :meth:`LuGreDamper.identified`;
    ``"lugre-paper"``: :meth:`LuGreDamper.from_paper` (Table 3 as printed); ``"linear"``:
    :class:`LinearDamper`; a ``.json`` path: the ANFIS or LuGre parameter file it holds (what
    ``mr-suspension fit-anfis`` writes), by its ``format``, whose current range must be the
    coil's (:data:`~mr_suspension_env.dampers.base.COIL_RANGE`: the action space and the
    passive frontier are). ``params`` go to that constructor.
    """
    if isinstance(name, str) and name not in _FACTORIES and name.endswith(".json"):
        return _from_file(Path(name), **params)
    return resolve("damper", name, _FACTORIES, DamperModel, **params)


def _from_file(path: Path, **params: Any) -> DamperModel:
    try:
        kind = json.loads(path.read_text()).get("format")
    except (OSError, ValueError, AttributeError) as error:
        raise ValueError(f"cannot read the damper parameter file {path}: {error}") from None
    if kind not in _FILE_FORMATS:
        raise ValueError(
            f"{path} is not a damper parameter file: its format is {kind!r}, not one of "
            f"{sorted(_FILE_FORMATS)}"
        )
    damper = _FILE_FORMATS[kind](path, **params)
    if tuple(damper.current_range) != COIL_RANGE:
        lo, hi = damper.current_range
        raise ValueError(f"{path}: its current range is {lo:g}-{hi:g} A; a damper of this "
                         f"package has the coil's range, {COIL_RANGE[0]:g}-{COIL_RANGE[1]:g} A "
                         "(the action space, the passive frontier)")  # fmt: skip
    return damper
