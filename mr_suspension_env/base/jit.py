"""The numba decorators of the simulation core."""

from __future__ import annotations

import pickle
import sys
import time
from pathlib import Path

import numba


def jit(function=None, **options):
    """``numba.njit`` with numpy's error model: a division by zero gives inf or nan (caught by
    the finite-state check) instead of a Python exception.

    Functions that take the damper's functions as arguments are inlined (``inline="always"``)
    into the kernels, which name the damper's functions as globals: numba cannot cache a
    kernel that calls a function it was handed. Small scalar functions are inlined too; larger
    ones are compiled on their own and called (:func:`called`): inlining those at every RK4
    stage multiplied the compile time and ran no faster.

    Functions of the core are not cached on their own: the generated kernels are
    (:mod:`mr_suspension_env.engine.kernels`), in a folder keyed on every source they compile,
    and so are a few array helpers called from Python that compile their own file only.
    """
    if function is None:
        return lambda f: jit(f, **options)
    options.setdefault("inline", "always")
    return numba.njit(error_model="numpy", **options)(function)


def called(function):
    """:func:`jit` for a function compiled on its own and called from the kernels (not
    inlined), without numba's reference counting (``_nrt=False``, an option outside numba's
    documented API). Such a function must not allocate. The counts are atomic updates of the
    arrays handed to the function, and in the parallel kernel both threads update the same
    arrays' counts, so they contend for them."""
    return jit(function, inline="never", _nrt=False)


#: Kernels known to be compiled in this process (cheaper to look up than numba's signatures).
_READY: set = set()
#: Wall time [s] this process spent compiling announced kernels (what a command reports).
COMPILED_SECONDS = [0.0]


def compile_announced(kernel, *args):
    """Call ``kernel(*args)``; if numba has to compile it (no cached version for these argument
    types), say so on stderr first and how long it took after."""
    if kernel in _READY:
        return kernel(*args)
    if _cached(kernel):
        try:
            result = kernel(*args)  # loads the compiled code from numba's cache
        except (pickle.UnpicklingError, EOFError) as error:
            folder = Path(kernel.py_func.__code__.co_filename).parent
            raise RuntimeError(
                f"numba's cache of the compiled core in {folder} is corrupt ({error}); deleting "
                "that folder is always safe: the next run compiles the core again"
            ) from None
        _READY.add(kernel)
        return result
    name = kernel.py_func.__name__
    print(
        f"mr_suspension_env: compiling the simulation core ({name}; once per install or edit "
        "of the core: up to about 30 s a kernel on a two-core machine) ...",
        file=sys.stderr,
    )
    start = time.perf_counter()
    result = kernel(*args)
    _READY.add(kernel)
    seconds = time.perf_counter() - start
    COMPILED_SECONDS[0] += seconds
    print(f"mr_suspension_env: compiled in {seconds:.0f} s", file=sys.stderr)
    return result


def _cached(kernel) -> bool:
    """Whether ``kernel`` is compiled in this process or has an entry in numba's cache."""
    if kernel.signatures:
        return True
    folder = Path(kernel.py_func.__code__.co_filename).parent / "__pycache__"
    return any(folder.glob(f"*.{kernel.py_func.__name__}-*.nbi"))
