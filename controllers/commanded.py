"""The quarter car driven by a known sequence of commands from a known state, and the gradient
of per-sample costs with respect to those commands: what the clairvoyant bound
(:mod:`mr_suspension_env.benchmark.bound`) and the nonlinear MPC
(:mod:`mr_suspension_env.controllers.nmpc`) both optimise.

:class:`CommandedRide` wraps the engine's compiled ride and its discrete adjoint
(:mod:`mr_suspension_env.engine.adjoint`): the environment's own period, so the samples it
writes are the environment's to rounding. The road is given at the stage times of every
nominal RK4 step (:meth:`CommandedRide.stage_times`), as elevation and velocity.
"""

from __future__ import annotations

import numpy as np

from mr_suspension_env.base.jit import compile_announced
from mr_suspension_env.base.records import P
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.dampers.forms import form_name
from mr_suspension_env.engine.adjoint import JACOBIAN, backward
from mr_suspension_env.engine.kernels import kernels
from mr_suspension_env.engine.outputs import OutputLayout
from mr_suspension_env.engine.params import pack
from mr_suspension_env.engine.period import coil_current
from mr_suspension_env.engine.rk4 import END, MIDDLE, START, stage_offset
from mr_suspension_env.metrics import wk_filter

#: The samples a ride writes per nominal step, in order: body acceleration [m/s^2],
#: suspension deflection [m], tyre load [N].
SAMPLES = ("body_acceleration", "deflection", "tyre_load")
#: The start of a ride: body position [m], body velocity [m/s], wheel position [m], wheel
#: velocity [m/s] (from static equilibrium, the road's elevation on the same datum) and the
#: coil current [A].
START_STATE = ("z_s", "v_s", "z_u", "v_u", "current")


class PeriodGrid:
    """What the quarter car's and the body cars' commanded rides share: the stage times of the
    period's RK4 grid and the coil lag, which is affine in the command and the period's first
    current."""

    def _schedule(self, p: np.ndarray, period: float) -> None:
        self.period = period
        self.substeps = int(p[P.substeps])
        self.offsets = stage_offsets(p)
        self.lag = np.array([[_affine(p, t) for t in row] for row in self.offsets])
        self.carried = np.array(_affine(p, period))

    def stage_times(self, periods: int) -> FloatArray:
        """(periods * substeps, 3): the times [s] from the ride's start of the start, middle
        and end of every nominal RK4 step: where :meth:`run` reads the road."""
        return (np.arange(periods)[:, None, None] * self.period + self.offsets[None]).reshape(-1, 3)

    def next_current(self, command: FloatArray, current: FloatArray) -> FloatArray:
        """The coil current [A] a period after one that began at ``current`` under
        ``command``."""
        return self.carried[0] * command + self.carried[1] * current


class CommandedRide(PeriodGrid):
    """Rides of the quarter car of ``config`` (an EnvConfig) under known commands, and their
    gradients, the cars in parallel (``parallel``: for long rides) or on one thread (for the
    short rides of a plan, called often). Dampers without internal states only: the adjoint
    does not follow them."""

    def __init__(self, config, parallel: bool = True) -> None:
        self.check(config)
        self.config = config
        #: the nominal RK4 step [s]: the metrics' sample interval, as the environment's
        self.h = config.control_period / config.substeps
        self.p, self._work_size = pack(config, wk_filter(1.0 / self.h), OutputLayout(config))
        self._work = np.zeros((0, self._work_size))
        compiled = kernels(form_name(config.damper))
        self.kernel = compiled.ride if parallel else compiled.ride_serial
        self.static_load = float(self.p[P.static_load])
        self._schedule(self.p, config.control_period)

    @staticmethod
    def check(config, who: str = "a ride under known commands") -> None:
        """Refuse a configuration whose damper has internal states (the adjoint does not follow
        them), in a message that says ``who`` needs it."""
        if config.damper.state_size:
            raise ValueError(
                f"{who} needs a damper without internal states (the ANFIS or the linear "
                f"model); {type(config.damper).__name__} has {config.damper.state_size} internal "
                f"state(s)"
            )

    def run(
        self, commands: FloatArray, start: FloatArray, road_z: FloatArray, road_v: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """The samples (cars, 3, steps: :data:`SAMPLES` at the start of each nominal step) and
        the stage derivatives of ``commands`` (cars, periods) [A] from ``start`` (cars, 5:
        :data:`START_STATE`) on the road ``road_z``, ``road_v`` (cars, steps, 3: elevation [m]
        and velocity [m/s] at :meth:`stage_times`)."""
        commands = np.ascontiguousarray(commands, dtype=float)
        if commands.ndim != 2:
            raise ValueError(f"commands must have shape (cars, periods); got {commands.shape}")
        cars, periods = commands.shape
        steps = periods * self.substeps
        for name, value, shape in (("start", start, (cars, len(START_STATE))),
                                   ("road_z", road_z, (cars, steps, 3)),
                                   ("road_v", road_v, (cars, steps, 3))):  # fmt: skip
            if np.shape(value) != shape:
                raise ValueError(f"{name} must have shape {shape}; got {np.shape(value)}")
        if self._work.shape[0] < cars:
            self._work = np.zeros((cars, self._work_size))
        samples = np.empty((cars, 3, steps))
        jac = np.empty((cars, steps, 4, JACOBIAN))
        compile_announced(
            self.kernel, self.p, commands, np.ascontiguousarray(start, dtype=float),
            np.ascontiguousarray(road_z, dtype=float), np.ascontiguousarray(road_v, dtype=float),
            samples, jac, self._work,
        )  # fmt: skip
        return samples, jac

    def gradient(self, jac: FloatArray, weights: FloatArray) -> FloatArray:
        """(cars, periods): d objective / d command, from ``weights`` (cars, 3, steps) = d
        objective / d sample and the stage derivatives ``jac`` of :meth:`run`."""
        if np.shape(weights) != (jac.shape[0], 3, jac.shape[1]):
            raise ValueError(
                f"weights must have the samples' shape {(jac.shape[0], 3, jac.shape[1])}; got "
                f"{np.shape(weights)}"
            )
        grad = np.empty((jac.shape[0], jac.shape[1] // self.substeps))
        backward(jac, np.ascontiguousarray(weights), self.h, self.lag, self.carried, grad)
        return grad


def _affine(p: np.ndarray, offset: float) -> tuple[float, float]:
    """(a, b) with coil_current(cmd, i0, offset) = a cmd + b i0."""
    return coil_current.py_func(p, 1.0, 0.0, offset), coil_current.py_func(p, 0.0, 1.0, offset)


def stage_offsets(p: np.ndarray) -> np.ndarray:
    """(substeps, 3): the times [s] from a period's start of the start, middle and end of each
    nominal RK4 step, on the engine's grid for the parameter vector ``p``."""
    return np.array(
        [
            [stage_offset.py_func(p, s, 0, 1, stage) for stage in (START, MIDDLE, END)]
            for s in range(int(p[P.substeps]))
        ]
    )
