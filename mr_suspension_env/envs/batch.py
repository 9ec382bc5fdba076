"""N quarter cars of one environment configuration, stepped together by the compiled core.

:class:`QuarterCarBatch` owns every integrated state of N cars in one array (the layout
:data:`mr_suspension_env.base.records.S`: body and wheel positions and velocities, the actual
coil current, the time, the filter road's window, the running episode metrics, then the
damper's internal states). One :meth:`~QuarterCarBatch.step` advances all cars by one control
period (:mod:`mr_suspension_env.engine.period`) and fills one output row per car: observation,
reward, its terms and the info values, in the columns of :class:`~.spec.OutputLayout`. The
single and the vector environment are glue over it.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np
from numpy.random import Generator

from mr_suspension_env import sensors
from mr_suspension_env.base.jit import compile_announced
from mr_suspension_env.base.records import (
    K_NODE,
    K_READINGS,
    K_ROAD,
    K_SENSOR,
    K_SIZE,
    S_SIZE,
    WINDOW,
    S,
)
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.dampers.forms import form_name
from mr_suspension_env.engine import rk4
from mr_suspension_env.engine.kernels import kernels, step_kernel
from mr_suspension_env.engine.outputs import PREVIEW_SCALE
from mr_suspension_env.engine.params import pack
from mr_suspension_env.engine.period import BOUNDS
from mr_suspension_env.envs import randomisation
from mr_suspension_env.envs.preview import RoadPreview
from mr_suspension_env.envs.spec import ESTIMATED_OBSERVATIONS, EnvConfig, OutputLayout
from mr_suspension_env.estimation import kalman_observation, quarter_car_estimator, readings
from mr_suspension_env.metrics import METRIC_SIZE, EpisodeMetrics
from mr_suspension_env.roads import HarmonicISO8608Road, Road, interpolate_periodic
from mr_suspension_env.roads import kernel as road_kernel
from mr_suspension_env.weighting import WeightingStates


class RoadBatch:
    """The roads of N cars that the core does not evaluate itself, sampled in numpy.

    Every random road gives each car its own realisation: harmonic ISO 8608 roads keep one
    stored realisation per car, stacked in float32 to halve the memory (elevation exact to
    1e-7 relative, road velocity to 1e-5 of its peak); any other road whose ``reset`` draws
    (a Road subclass that overrides it) is copied once per car. Deterministic roads are the
    same for every car and are evaluated once.
    """

    def __init__(self, road: Road, n_cars: int) -> None:
        self.road, self.n = road, n_cars
        self.stored = type(road) is HarmonicISO8608Road
        random = type(road).reset is not Road.reset
        self.copies = (
            [copy.deepcopy(road) for _ in range(n_cars)] if random and not self.stored else None
        )
        self._z: np.ndarray | None = None
        self._slope: np.ndarray | None = None

    def reset(self, index: int, rng: Generator) -> None:
        if self.copies is not None:
            self.copies[index].reset(rng)
            return
        self.road.reset(rng)
        if self.stored:
            z, slope = self.road.grid
            if self._z is None:
                self._z = np.zeros((self.n, z.size), dtype=np.float32)
                self._slope = np.zeros((self.n, z.size), dtype=np.float32)
            self._z[index], self._slope[index] = z, slope

    def sample(self, t: FloatArray) -> FloatArray:
        """(N, 2, K): elevation [m] and vertical velocity [m/s] at the times ``t`` (N, K)."""
        if self.copies is not None:
            z = np.stack([r.elevation(tn) for r, tn in zip(self.copies, t, strict=True)])
            v = np.stack([r.velocity(tn) for r, tn in zip(self.copies, t, strict=True)])
        elif self.stored:
            road = self.road
            z, slope = interpolate_periodic(road.speed * t / road.dx, self._z, self._slope, road.dx)
            v = road.speed * slope
        else:
            z, v = self.road.elevation(t), self.road.velocity(t)
        return np.ascontiguousarray(np.stack([z, v], axis=1), dtype=float)


class QuarterCarBatch:
    """N quarter cars of one environment configuration, stepped together as arrays."""

    def __init__(self, config: EnvConfig, n_cars: int) -> None:
        self.config, self.n = config, int(n_cars)
        self.layout = OutputLayout(config)
        self._form = form_name(config.damper)
        h = config.control_period / config.substeps
        states = config.damper.state_size
        self.state = np.zeros((self.n, S_SIZE + states))
        self.keys = np.zeros((self.n, K_SIZE), dtype=np.uint64)  # the columns of base.records
        self.metrics = EpisodeMetrics(
            self.n,
            h,
            config.vehicle.static_tyre_load,
            data=self.state[:, S.metrics : S.metrics + METRIC_SIZE],
        )
        packed, work = pack(config, self.metrics.sos, self.layout)
        # the parameter table of the kernels: one row per car if each draws its own
        # (domain randomisation), else one row all cars share
        self.params = np.tile(packed, (self.n if config.randomise else 1, 1))
        #: each car's randomised values of its present episode (None: not randomised), and
        #: the road it drew (the configuration's if it draws none)
        self.drawn: list[dict | None] = [None] * self.n
        self._roads_drawn = [config.road] * self.n
        self.out = np.zeros((self.n, self.layout.size))
        self._work = np.zeros((self.n, work))
        mode = road_kernel.mode(config.road)
        self.filter_road = mode == road_kernel.FILTER
        self.roads = RoadBatch(config.road, self.n) if mode == road_kernel.FROM_NUMPY else None
        self._no_road = np.zeros((self.n, 2, 0))
        self._stage_grids: dict[int, FloatArray] = {}
        self.estimator = self.wk = None
        if config.observation in ESTIMATED_OBSERVATIONS:
            self.estimator = quarter_car_estimator(config, self.n)
        if config.observation == "kalman-wk":
            self.wk = WeightingStates(config.control_period, self.n)
        self.preview = None
        if config.preview is not None:
            self.preview = RoadPreview(config, self.n, self.filter_road, self.roads)
        self._bind_kernels()

    def _bind_kernels(self) -> None:
        self.kernels = kernels(self._form)
        self.step_kernel = step_kernel(self.kernels, self.n)
        self._announce = True

    # A copy (copy.deepcopy, pickle) finds the kernels again by the damper form's name and
    # keeps its metrics as a view of its own state (a copied view is not one).
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["kernels"], state["step_kernel"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.metrics.data = self.state[:, S.metrics : S.metrics + METRIC_SIZE]
        self._bind_kernels()

    # ------------------------------------------------------------------ views of the state
    @property
    def x(self) -> FloatArray:
        """(N, 4): body position and velocity, wheel position and velocity [m, m/s]."""
        return self.state[:, S.z_s : S.v_u + 1]

    @property
    def z(self) -> FloatArray:
        """(N, k): the damper's internal states."""
        return self.state[:, S_SIZE:]

    @property
    def current(self) -> FloatArray:
        return self.state[:, S.current]

    @property
    def time(self) -> FloatArray:
        return self.state[:, S.time]

    # ------------------------------------------------------------------ episodes
    def reset(self, index: int | Sequence[int], rng: Generator | Sequence[Generator]) -> None:
        """Cars ``index`` (one or a sequence) at rest at static equilibrium, coil off, t = 0,
        each on a new road drawn from its own generator in ``rng``."""
        indices = np.atleast_1d(np.asarray(index, dtype=np.int64))
        rngs = [rng] if isinstance(rng, Generator) else list(rng)
        if len(rngs) != indices.size:
            raise ValueError(f"need one generator per car; got {len(rngs)} for {indices.size}")
        self.state[indices] = 0.0
        self.state[indices, S_SIZE:] = self.config.damper.initial_state()
        road = self.config.road
        if self.filter_road:
            keys = []
            for generator in rngs:
                road.reset(generator)
                keys.append(road.key)
            self.keys[indices, K_ROAD] = keys
            self.keys[indices, K_NODE] = 0
        elif self.roads is not None:
            for i, generator in zip(indices, rngs, strict=True):
                self.roads.reset(i, generator)
        for i, generator in zip(indices, rngs, strict=True):  # after the road: same roads
            key, offsets = sensors.draw(self.config.sensors, generator)
            self.keys[i, K_SENSOR], self.keys[i, K_READINGS] = key, 0
            self.state[i, S.sensor_bias : S.sensor_bias + 3] = offsets
        if self.config.randomise is not None:  # last: the same roads and sensors
            for i, generator in zip(indices, rngs, strict=True):
                self._randomise(i, generator)
        if self.filter_road:
            nodes = self._first_nodes(indices)
            window = S.road + WINDOW.y0
            self.state[indices, window : window + 4] = nodes  # y0, z0, y1, z1
            self.state[indices, S.road + WINDOW.level] = nodes[:, 1]  # the road starts level
        if self.estimator is not None:
            self.estimator.reset(indices)
        if self.wk is not None:
            self.wk.reset(indices)
        if self.preview is not None:
            self.preview.reset(indices, self.keys[indices, K_ROAD], self.keys[indices, K_SENSOR])

    def _randomise(self, car: int, rng: Generator) -> None:
        """Draw car ``car``'s values for its new episode and pack its own parameter row."""
        spec = self.config.randomise
        values = spec.draw(self.config, rng)
        drawn = spec.apply(self.config, values)
        self.params[car] = pack(drawn, self.metrics.sos, self.layout)[0]
        self.metrics.static_load[car] = drawn.vehicle.static_tyre_load
        self.drawn[car], self._roads_drawn[car] = values, drawn.road

    def _first_nodes(self, cars: np.ndarray) -> FloatArray:
        """The filter road's first two nodes of ``cars`` from their keys: one call for the
        configuration's road, one per car where each drew its road class."""
        keys = self.keys[cars, K_ROAD]
        spec = self.config.randomise
        if spec is None or not spec.draws_road:
            return self.config.road.first_nodes(keys)
        return np.vstack([
            self._roads_drawn[car].first_nodes(keys[k : k + 1]) for k, car in enumerate(cars)
        ])  # fmt: skip

    def episode_metrics(self, car: int) -> dict:
        """Car ``car``'s episode metrics so far, with the values it drew if randomised."""
        result = self.metrics.result(car)
        if self.drawn[car] is not None:
            result.update(randomisation.info(self.drawn[car]))
        return result

    def observation_at_rest(self, index: int | Sequence[int]) -> FloatArray:
        """Observations of cars ``index`` at their present state (after :meth:`reset`: at rest
        at the start of the road, the sensors' first reading): shape (m,) for one car, (k, m)
        for k."""
        indices = np.atleast_1d(np.asarray(index, dtype=np.int64))
        road_in = self._road_inputs(np.zeros(1)) if self.roads else self._no_road
        compile_announced(
            self.kernels.look, self.params, self.state, self.keys, road_in, self.out, self._work,
            indices,
        )  # fmt: skip
        observations = self.observations(indices)
        return observations[0] if np.ndim(index) == 0 else observations

    def observations(self, cars: np.ndarray | slice = slice(None)) -> FloatArray:
        """The observations (k, m) of ``cars`` from the last output rows (a copy); for an
        estimated mode ("kalman", "kalman-wk") from the estimator's present estimate; with the
        road-preview sensor, its readings after them (read now: call once per step)."""
        core = self.out[cars, self.layout.observation]
        if self.estimator is None:
            observation = core.copy()
        else:
            wk = None if self.wk is None else self.wk.x[cars]
            observation = kalman_observation(self.estimator.x[cars], core, wk)
        if self.preview is None:
            return observation
        ahead = self.preview.read(self.time[cars], cars) / PREVIEW_SCALE
        return np.hstack([observation, ahead])

    # ------------------------------------------------------------------ stepping
    def step(self, action) -> FloatArray:
        """Advance every car by one control period; returns the output rows (N, layout.size).

        ``action`` holds one value per car in the configured action mode; out-of-range
        values are clipped and flagged, non-finite ones raise ValueError before anything moves.
        The returned array is the batch's own and is overwritten by the next step.
        """
        actions = np.asarray(action, dtype=np.float64)
        if actions.shape != (self.n,) or not actions.flags.c_contiguous:
            if actions.size != self.n:
                raise ValueError(
                    f"expected {self.n} action value(s), shape "
                    f"{(self.n, 1) if self.n > 1 else (1,)}; got shape {actions.shape}"
                )
            actions = np.ascontiguousarray(actions.reshape(self.n))
        refine, road_in = 0, self._no_road  # 0: each car refines its own steps if it must
        if self.roads is not None:  # the stage times must be known here: one refinement
            refine = self.refinement()
            road_in = self._road_inputs(self._stage_offsets(refine))
        args = (self.params, self.state, self.keys, road_in, actions, refine, self.out, self._work)
        if self._announce:  # the first step may compile the kernel: say so
            self._announce = False
            status = compile_announced(self.step_kernel, *args)
        else:
            status = self.step_kernel(*args)
        if status:
            self._fail(status, actions)
        if self.estimator is not None:
            reading, current = readings(self.out[:, self.layout.observation])
            self.estimator.update(reading, current)
            if self.wk is not None:
                self.wk.update(reading[:, 0])
        return self.out

    def refinement(self) -> int:
        """The most RK4 steps per nominal step any car takes in the next period (each car
        chooses its own when the core evaluates the road; all take this one otherwise)."""
        return self.kernels.refinement(self.params, self.state, self._work)

    def _fail(self, status: int, actions: FloatArray) -> None:
        if status < 0:
            raise ValueError(f"actions must be finite; got {actions[~np.isfinite(actions)][:5]}")
        x = self.state[:, S.z_s : S.v_u + 1]
        positions, velocities = x[:, [0, 2]], x[:, [1, 3]]
        sane = np.isfinite(x).all(axis=1)
        sane &= (np.abs(positions) < BOUNDS[0]).all(axis=1)
        sane &= (np.abs(velocities) < BOUNDS[1]).all(axis=1)
        cars = np.flatnonzero(~sane)
        which = f" (cars {cars[:10].tolist()})" if cars.size else ""
        raise FloatingPointError(
            f"the state of {status} car(s){which} became non-finite or left the physical bounds "
            f"(|z| < {BOUNDS[0]:g} m, |v| < {BOUNDS[1]:g} m/s, |a| < {BOUNDS[2]:g} m/s^2) by "
            f"t = {self.time.max():.4f} s: the integration failed for this damper and road "
            "(a smaller control_period or more substeps may help)"
        )

    def _stage_offsets(self, refine: int) -> FloatArray:
        """The period's stage times [s] from its start, ``refine`` RK4 steps per nominal step:
        the engine's grid (:func:`mr_suspension_env.engine.rk4.stage_offset`), computed once
        per refinement."""
        if refine not in self._stage_grids:
            grid = [0.0]
            for s in range(self.config.substeps):
                for r in range(refine):
                    for stage in (rk4.MIDDLE, rk4.END):
                        grid.append(rk4.stage_offset.py_func(self.params[0], s, r, refine, stage))
            self._stage_grids[refine] = np.array(grid)
        return self._stage_grids[refine]

    def _road_inputs(self, offsets: FloatArray) -> FloatArray:
        return self.roads.sample(self.time[:, None] + offsets)
