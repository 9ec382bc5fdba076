"""The one numba decorator of the simulation core."""

from __future__ import annotations

import numba


def jit(function=None, **options):
    """``numba.njit`` with numpy's error model: a division by zero gives inf or nan (caught by
    the finite-state check) instead of a Python exception.

    Functions that take the damper's functions as arguments are inlined (``inline="always"``)
    into the kernels, which name the damper's functions as globals: numba cannot cache a
    kernel that calls a function it was handed. The others are compiled on their own and left
    to LLVM to inline, which compiles much faster than numba's inlining.

    Functions of the core are not cached on their own: only the generated kernels are
    (:mod:`mr_suspension_env.core.kernels`), in a folder keyed on every source they compile.
    """
    if function is None:
        return lambda f: jit(f, **options)
    options.setdefault("inline", "always")
    return numba.njit(error_model="numpy", **options)(function)
