"""A half or full car driven by known commands of every damper from a known state, and the
gradient of per-sample costs with respect to those commands: what the body cars' clairvoyant
bound (:mod:`mr_suspension_env.benchmark.bound`) and nonlinear MPC
(:mod:`mr_suspension_env.controllers.body_nmpc`) optimise, as
:class:`~mr_suspension_env.controllers.commanded.CommandedRide` is the quarter car's.

:class:`BodyCommandedRide` wraps the engine's compiled ride and its discrete adjoint
(:mod:`mr_suspension_env.engine.body_adjoint`): the environment's own body period, so the
samples it writes are the environment's to rounding. Each wheel's road is given at the stage
times of every nominal RK4 step (:meth:`BodyCommandedRide.stage_times`), as elevation and
velocity.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium.utils import seeding

from mr_suspension_env.base.jit import compile_announced
from mr_suspension_env.controllers.commanded import CommandedRide, PeriodGrid
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.dampers.forms import form_name
from mr_suspension_env.engine.body_adjoint import COLUMNS, ROWS, SAMPLE_SIZE, SAMPLES, backward
from mr_suspension_env.engine.kernels import kernels
from mr_suspension_env.engine.params import pack_body
from mr_suspension_env.envs.body_batch import BodyCarBatch
from mr_suspension_env.vehicle import body
from mr_suspension_env.vehicle.body import MAX_CORNERS, X_SIZE

__all__ = ["SAMPLES", "BodyCommandedRide"]


class BodyCommandedRide(PeriodGrid):
    """Rides of the half or full car of ``config`` (a BodyCarConfig) under known commands of
    every damper, and their gradients, the cars in parallel (``parallel``) or on one thread.
    Dampers without internal states only."""

    def __init__(self, config, parallel: bool = True) -> None:
        CommandedRide.check(config)
        self.config = config
        self.corners = config.corners
        #: the nominal RK4 step [s]: the metrics' sample interval, as the environment's
        self.h = config.control_period / config.substeps
        self.p, self.b, self._work_size = pack_body(config)
        self._work = np.zeros((0, 1 + self.corners, self._work_size))
        self.kernels = kernels(form_name(config.damper))
        self.kernel = self.kernels.body_ride if parallel else self.kernels.body_ride_serial
        self.static_load = np.array([self.b[body.corner.py_func(c) + body.CORNER.static_load]
                                     for c in range(self.corners)])  # fmt: skip
        self._schedule(self.p, config.control_period)
        #: the seat's levers on the body's accelerations, each corner's deflection per state
        self.seat = self.b[body.BODY.seat : body.BODY.seat + body.BODY_DOF].copy()
        self.deflection = np.zeros((self.corners, X_SIZE))
        for j in range(X_SIZE):
            unit = np.zeros(X_SIZE)
            unit[j] = 1.0
            for c in range(self.corners):
                self.deflection[c, j] = body.deflection.py_func(self.b, c, unit, 0)[0]

    @property
    def start_size(self) -> int:
        """The entries of a start: the 14 states, then each corner's coil current."""
        return X_SIZE + self.corners

    def road_stages(self, seeds: Sequence[int]) -> tuple[FloatArray, FloatArray]:
        """Each wheel's road (elevation [m], velocity [m/s]) at the stage times of a whole
        episode, (seeds, steps, 3, corners), for the roads cars of the environment reset with
        ``seeds`` drive (their batch draws the road first)."""
        batch = BodyCarBatch(self.config, len(seeds))
        batch.reset(np.arange(len(seeds)), [seeding.np_random(int(s))[0] for s in seeds])
        times = self.stage_times(self.config.max_steps)
        shape = (len(seeds), times.shape[0], 3, self.corners)
        road_z, road_v = np.zeros(shape), np.zeros(shape)
        self.kernels.body_road_stages(self.b, batch.grid, times, road_z, road_v)
        return road_z, road_v

    def run(
        self, commands: FloatArray, start: FloatArray, road_z: FloatArray, road_v: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """The samples (cars, :data:`SAMPLES` (11), steps) and the stage derivatives of
        ``commands`` (cars, periods, corners) [A] from ``start`` (cars, :attr:`start_size`)
        on the roads ``road_z``, ``road_v`` (cars, steps, 3, corners)."""
        commands = np.ascontiguousarray(commands, dtype=float)
        if commands.ndim != 3 or commands.shape[2] != self.corners:
            raise ValueError(f"commands must have shape (cars, periods, {self.corners}); got "
                             f"{commands.shape}")  # fmt: skip
        cars, periods, _ = commands.shape
        steps = periods * self.substeps
        for name, value, shape in (("start", start, (cars, self.start_size)),
                                   ("road_z", road_z, (cars, steps, 3, self.corners)),
                                   ("road_v", road_v, (cars, steps, 3, self.corners))):  # fmt: skip
            if np.shape(value) != shape:
                raise ValueError(f"{name} must have shape {shape}; got {np.shape(value)}")
        if self._work.shape[0] < cars:
            self._work = np.zeros((cars, 1 + self.corners, self._work_size))
        full = np.zeros((cars, X_SIZE + MAX_CORNERS))
        full[:, : self.start_size] = start
        samples = np.empty((cars, SAMPLE_SIZE, steps))
        jac = np.empty((cars, steps, 4, ROWS, COLUMNS))
        compile_announced(
            self.kernel, self.p, self.b, commands, full,
            np.ascontiguousarray(road_z, dtype=float), np.ascontiguousarray(road_v, dtype=float),
            samples, jac, self._work,
        )  # fmt: skip
        return samples, jac

    def gradient(self, jac: FloatArray, weights: FloatArray) -> FloatArray:
        """(cars, periods, corners): d objective / d command, from ``weights`` (cars, 11,
        steps) = d objective / d sample and the stage derivatives ``jac`` of :meth:`run`."""
        shape = (jac.shape[0], SAMPLE_SIZE, jac.shape[1])
        if np.shape(weights) != shape:
            raise ValueError(f"weights must have the samples' shape {shape}; got "
                             f"{np.shape(weights)}")  # fmt: skip
        grad = np.empty((jac.shape[0], jac.shape[1] // self.substeps, self.corners))
        backward(jac, np.ascontiguousarray(weights, dtype=float), self.h, self.lag, self.carried,
                 self.seat, self.deflection, grad)  # fmt: skip
        return grad
