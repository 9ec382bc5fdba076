"""The interface every damper force model implements, in SI units on the damper axis.

A damper model is a pure function of the damper's motion, the coil current and (for models
with internal dynamics) an internal state. It never steps itself: whoever simulates it (the
environment, or :func:`mr_suspension_env.engine.rig.drive`) integrates
:meth:`DamperModel.state_derivative`.

Conventions:

* ``displacement`` d [m]: damper extension from its mid-stroke position (positive = extension).
* ``velocity`` v [m/s]: rate of extension.
* ``current`` I [A]: the actual coil current, within :attr:`DamperModel.current_range`.
* the returned force F [N] is positive when it resists extension, so a dissipative damper has
  F with the sign of v.

Array arguments broadcast against each other (numpy rules). A state has the shape
``broadcast_shape + (state_size,)``.

Compiled form
-------------
The environments and the test rig run a damper through its *kernel form*, scalar functions
compiled with numba beside the class's numpy interface (:mod:`mr_suspension_env.dampers.forms`
says what they are and how to register one for a new class). Each formula is written once, as
a scalar function of arithmetic and numpy ufuncs that the kernel form compiles and the numpy
interface runs on arrays through ``.py_func``; where the compiled form needs loops and scratch
rows (the ANFIS), the numpy interface runs the compiled form over its points instead. The
kernel form's parameters are laid out by named records
(:func:`mr_suspension_env.base.records.offsets`, written by :func:`pack_record`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mr_suspension_env.base.records import DAMPER

FloatArray = NDArray[np.float64]

#: Tolerance on the current range: values this close outside it are taken as the bound.
CURRENT_TOLERANCE = 1e-9


def as_finite(name: str, value: ArrayLike) -> FloatArray:
    """``value`` as a float array, or ValueError naming ``name`` if it holds NaN or infinity."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(
            f"{name} must be a real number or an array of them, got {value!r}"
        ) from error
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; got NaN or infinity in {array!r}")
    return array


def broadcast_inputs(**arrays: FloatArray) -> list[FloatArray]:
    """Broadcast the named arrays together, with an error that names them and their shapes."""
    try:
        return list(np.broadcast_arrays(*arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{name} {np.shape(a)}" for name, a in arrays.items())
        raise ValueError(f"inputs do not broadcast to one shape: {shapes}") from None


def pack_record(record: Any, size: int, **values: ArrayLike) -> FloatArray:
    """A block of ``size`` floats laid out by ``record``, a named tuple of offsets made by
    :func:`mr_suspension_env.base.records.offsets`, with each field holding ``values[field]``:
    how a kernel form's ``pack`` writes its parameters by name, in the units its compiled
    functions read them in."""
    if set(values) != set(record._fields):
        raise ValueError(
            f"{type(record).__name__} has the fields {record._fields}; got {sorted(values)}"
        )
    block = np.zeros(size)
    ends = (*record[1:], size)
    for field, start, end in zip(record._fields, record, ends, strict=True):
        block[start:end] = values[field]
    return block


def parameter_vector(params: FloatArray) -> FloatArray:
    """A parameter vector of the core holding only a damper's block ``params`` at
    :data:`~mr_suspension_env.base.records.DAMPER`: what a damper's compiled functions read
    when its numpy interface runs them directly."""
    p = np.zeros(DAMPER + params.size)
    p[DAMPER:] = params
    return p


#: The coil current range [A] of the paper's damper: the environments' action space, the
#: passive frontier's currents and every built-in model's range. A parameter file of another
#: range is refused (:func:`mr_suspension_env.dampers.make_damper`).
COIL_RANGE = (0.0, 0.8)


class DamperModel(ABC):
    """A damper force model (SI units) with an optional internal state.

    Subclasses set :attr:`name`, :attr:`state_size` and :attr:`current_range` and implement
    :meth:`_force`; models with ``state_size > 0`` also implement :meth:`_state_derivative`.
    The public methods validate their inputs (finite values, broadcastable shapes, current in
    range) and fail with a message that says what is allowed.
    """

    #: Short name, as accepted by :func:`mr_suspension_env.dampers.make_damper`.
    name: str = "damper"
    #: Number of internal states (0 for a static force map).
    state_size: int = 0
    #: Range of coil current [A] the model is valid for.
    current_range: tuple[float, float] = COIL_RANGE

    # ----------------------------------------------------------------------------- public API
    def initial_state(self, shape: tuple[int, ...] = ()) -> FloatArray:
        """The state of a damper at rest that has never moved, for a batch of ``shape``."""
        return np.zeros((*tuple(shape), self.state_size))

    def force(
        self,
        displacement: ArrayLike,
        velocity: ArrayLike,
        current: ArrayLike,
        state: ArrayLike | None = None,
    ) -> FloatArray:
        """Damper force [N] (positive resists extension)."""
        d, v, i, z = self._inputs(displacement, velocity, current, state)
        return self._force(d, v, i, z)

    def state_derivative(
        self,
        displacement: ArrayLike,
        velocity: ArrayLike,
        current: ArrayLike,
        state: ArrayLike | None = None,
    ) -> FloatArray:
        """Time derivative of the internal state (state units per second)."""
        d, v, i, z = self._inputs(displacement, velocity, current, state)
        if self.state_size == 0:
            return np.zeros((*d.shape, 0))
        return self._state_derivative(d, v, i, z)

    def domain_excess(self, displacement: ArrayLike, velocity: ArrayLike) -> FloatArray:
        """How far (d, v) lies outside the domain the model was fitted on (0 = inside).

        The base model has no fitted domain and returns zeros; data-driven models override it.
        """
        d = as_finite("displacement", displacement)
        v = as_finite("velocity", velocity)
        d, v = broadcast_inputs(displacement=d, velocity=v)
        return np.zeros(d.shape)

    def state_stiffness(self, d: FloatArray, v: FloatArray, i: FloatArray) -> FloatArray:
        """Bound [1/s] on the eigenvalues of d(state rate)/d(state), for the integrator.

        Validated inputs (the inner loop calls it); zero for models without internal states.
        """
        return np.zeros(np.shape(d))

    def sliding_state(self, velocity: ArrayLike, current: ArrayLike) -> FloatArray:
        """The internal state after steady motion at ``velocity`` [m/s] and ``current`` [A]
        (shape ``broadcast shape + (state_size,)``); the inverse model's guess when the state
        is not known. The base model: the state at rest."""
        return self.initial_state(np.broadcast_shapes(np.shape(velocity), np.shape(current)))

    def outside_domain(self, displacement: ArrayLike, velocity: ArrayLike) -> NDArray[np.bool_]:
        """True where (d, v) lies where the model must not be trusted (base: nowhere)."""
        return np.zeros(np.broadcast_shapes(np.shape(displacement), np.shape(velocity)), dtype=bool)

    # ------------------------------------------------------------------------ for subclasses
    @abstractmethod
    def _force(self, d: FloatArray, v: FloatArray, i: FloatArray, z: FloatArray) -> FloatArray:
        """Force [N] from validated, broadcast inputs; ``z`` has shape ``d.shape + (n,)``."""

    def _state_derivative(
        self, d: FloatArray, v: FloatArray, i: FloatArray, z: FloatArray
    ) -> FloatArray:
        raise NotImplementedError(f"{type(self).__name__} has states but no derivative")

    def check_current(self, current: ArrayLike) -> FloatArray:
        """``current`` as a float array inside :attr:`current_range`, or a ValueError."""
        i = as_finite("current", current)
        lo, hi = self.current_range
        if np.any(i < lo - CURRENT_TOLERANCE) or np.any(i > hi + CURRENT_TOLERANCE):
            bad = i[(i < lo - CURRENT_TOLERANCE) | (i > hi + CURRENT_TOLERANCE)]
            raise ValueError(
                f"current must lie in [{lo}, {hi}] A for the {self.name} damper "
                f"(its valid range); got {bad.ravel()[:5]}"
            )
        return np.clip(i, lo, hi)

    def _inputs(
        self,
        displacement: ArrayLike,
        velocity: ArrayLike,
        current: ArrayLike,
        state: ArrayLike | None,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        d = as_finite("displacement", displacement)
        v = as_finite("velocity", velocity)
        i = self.check_current(current)
        d, v, i = broadcast_inputs(displacement=d, velocity=v, current=i)
        if state is None:
            z = self.initial_state(d.shape)
        else:
            z = as_finite("state", state)
            if z.shape[-1:] != (self.state_size,):
                raise ValueError(
                    f"state of the {self.name} damper must have a last axis of length "
                    f"{self.state_size}; got shape {z.shape}"
                )
            try:
                shape = np.broadcast_shapes(d.shape, z.shape[:-1])
            except ValueError:
                raise ValueError(
                    f"state shape {z.shape} does not broadcast with the inputs' shape {d.shape} "
                    f"(expected {(*d.shape, self.state_size)})"
                ) from None
            d, v, i = (np.broadcast_to(a, shape) for a in (d, v, i))
            z = np.broadcast_to(z, (*shape, self.state_size))
        return d, v, i, z
