"""The numba decorators of the simulation core."""

from __future__ import annotations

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
