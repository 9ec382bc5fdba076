"""The compiled entry points of the core for one damper model, and their on-disk cache.

numba compiles a kernel once per damper model (its functions are globals of the kernel:
numba cannot cache a kernel that takes them as arguments). For each damper form
(:func:`mr_suspension_env.dampers.compiled_form`) this module copies the kernels' module,
:mod:`mr_suspension_env.engine.kernel_template`, into the cache with its import of the damper
form's functions naming that form, imports the copy, and lets numba cache its compiled code
next to it. numba checks a cached kernel against its own file only, not against the functions
it inlined from other files; so the folder of the generated modules is named after a hash of
every source the kernels compile (:data:`SOURCES`, the damper form's own file, the numba and
Python versions): an edit of any of them, in an editable install too, selects a new folder
and the next run compiles afresh.

The cache lives in ``$MR_SUSPENSION_ENV_CACHE`` if set, else in
``$XDG_CACHE_HOME/mr_suspension_env`` (``~/.cache/mr_suspension_env``). Folders of older
sources are left there; deleting the cache folder is always safe.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

import numba

from mr_suspension_env.dampers.forms import FUNCTIONS

PACKAGE = Path(__file__).resolve().parents[1]
#: The package's sources that the kernels compile (patterns relative to the package).
SOURCES = (
    "base/*.py",
    "vehicle/*.py",
    "dampers/*.py",
    "roads/*.py",
    "metrics.py",
    "engine/*.py",
)

#: The kernels' module; its copy for a damper form imports that form's functions.
TEMPLATE = Path(__file__).with_name("kernel_template.py")
_FORM_IMPORT = f"from mr_suspension_env.dampers.linear import {', '.join(FUNCTIONS)}"


def cache_root() -> Path:
    explicit = os.environ.get("MR_SUSPENSION_ENV_CACHE")
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "mr_suspension_env"


# The sources as this process imported them: a key read from disk later would name a folder
# for sources edited since, while numba compiled the code in memory.
_SNAPSHOT = {f: f.read_bytes() for pattern in SOURCES for f in PACKAGE.glob(pattern)}


def source_key(extra: tuple[Path, ...] = ()) -> str:
    """Hash of the kernels' sources as imported (and the files ``extra``), numba's and
    Python's versions."""
    digest = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in sorted(set(_SNAPSHOT) | set(extra)):
        digest.update(
            str(path.relative_to(PACKAGE) if path.is_relative_to(PACKAGE) else path).encode()
        )
        digest.update(_SNAPSHOT[path] if path in _SNAPSHOT else path.read_bytes())
    return digest.hexdigest()[:16]


_LOADED: dict[str, ModuleType] = {}

#: Batches of at least this many quarter cars, or half or full cars, step in numba's parallel
#: loop, smaller ones on the calling thread: below it the threads' start and wait cost more
#: than they share out (``python -m speed.threads`` prints the two rates per batch size).
PARALLEL_FROM = {"quarter": 16, "body": 8}


def step_kernel(module: ModuleType, cars: int, body: bool = False):
    """The stepping kernel of ``module`` (:func:`kernels`) for a batch of ``cars`` quarter
    cars, or of half or full cars if ``body``: parallel from :data:`PARALLEL_FROM` cars."""
    parallel = cars >= PARALLEL_FROM["body" if body else "quarter"]
    name = "step_many" if parallel else "step_serial"
    return getattr(module, f"body_{name}" if body else name)


def _template() -> str:
    """The kernels' module as this process imported the sources (:data:`SOURCES` holds it)."""
    text = _SNAPSHOT[TEMPLATE.resolve()].decode()
    if _FORM_IMPORT not in text:  # pragma: no cover - a broken edit of the template
        raise RuntimeError(f"{TEMPLATE} lost its damper-form import line {_FORM_IMPORT!r}")
    return text


def kernels(module_name: str) -> ModuleType:
    """The kernel module for the damper form ``module_name`` (written and imported once per
    process; compiled by numba on first use of each kernel, or loaded from its cache)."""
    if module_name in _LOADED:
        return _LOADED[module_name]
    form = importlib.import_module(module_name)
    folder = cache_root() / source_key((Path(form.__file__).resolve(),))
    stem = "kernels_" + module_name.replace(".", "_")
    path = folder / f"{stem}.py"
    text = _template().replace(_FORM_IMPORT, f"from {module_name} import {', '.join(FUNCTIONS)}")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:  # rewriting would invalidate the cache
            partial = path.with_suffix(f".{os.getpid()}.tmp")
            partial.write_text(text)
            partial.replace(path)
    except OSError as error:
        raise OSError(
            f"the compiled core's cache folder {folder} cannot be written ({error}); set "
            "MR_SUSPENSION_ENV_CACHE to a writable folder (deleting the cache folder is always "
            "safe)"
        ) from None
    name = f"_mr_suspension_env_{stem}"  # registered: numba's cache imports it by name
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _LOADED[module_name] = module
    return module
