"""The batched simulation core shared by the single and the vector environment.

:class:`QuarterCarBatch` owns every integrated state of N cars in one array (body and wheel
positions and velocities, the actual coil current, the time, the road generator's window, the
running episode metrics, the compiled core's copy of its last evaluation, and the damper's
internal states). One :meth:`~QuarterCarBatch.step` advances all cars by one control period
with ``substeps`` classical Runge-Kutta steps and fills one output row per car: observation,
reward and its terms, and the info values (:data:`~mr_suspension_env.envs.fast.INFO_KEYS`).
The coil current is integrated exactly (first-order lag towards the held command) and the road
is sampled at every Runge-Kutta stage time. The compiled core
(:mod:`mr_suspension_env.envs.fast`) runs the package's dampers; the numpy reference here runs
any DamperModel and is what the compiled core is tested against.

Integrator choice: the ANFIS force is steep near zero velocity (about 130 kN s/m on the damper
axis at 0.8 A), which makes explicit Euler at 1 ms unreliable. RK4 with steps of 2 ms (5 per
default 10 ms control period) changes the RMS body acceleration, deflection and dynamic tyre
load of a 20 s class C run at 20 m/s by at most 0.03 % against a 10 times finer step, at 0,
0.4 and 0.8 A (``tests/envs/test_convergence.py``). Damper models with stiff internal states
(the LuGre z: rate a0 |v|, thousands per second on rough roads) report
:meth:`~mr_suspension_env.dampers.DamperModel.state_stiffness`; when stiffness x step would
exceed :data:`STIFF_STEP` for any car at the start of a control period, that period is run
with proportionally more, smaller RK4 steps for the whole batch (metrics and rewards keep
their nominal sample rate).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.random import Generator

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs import fast
from mr_suspension_env.envs.fast import (
    CACHE,
    CURRENT,
    DAMPER,
    INFO,
    METRICS,
    OBS,
    OUT_SIZE,
    REWARD,
    ROAD,
    TERMS,
    TIME,
)
from mr_suspension_env.envs.spec import (
    OBSERVATIONS,
    REWARD_TERMS,
    EnvConfig,
    command_from_action,
)
from mr_suspension_env.metrics import EpisodeMetrics
from mr_suspension_env.roads import (
    HarmonicISO8608Road,
    Road,
    interpolate_periodic,
)
from mr_suspension_env.vehicle import evaluate

#: Largest (state stiffness x RK4 step) allowed for damper states before the step is refined;
#: RK4 is stable up to 2.78 and accurate well below it.
STIFF_STEP = 1.0

#: Action dtypes the kernels take as they are (native byte order; others are converted)
_F32, _F64 = np.dtype(np.float32), np.dtype(np.float64)
_FLOATS = (_F32, _F64)


class RoadBatch:
    """Roads for N cars that are not generated inside the core, sampled as (N, K) arrays.

    Harmonic ISO 8608 roads keep one stored realisation per car, stacked in float32 to halve
    the memory (elevation exact to 1e-7 relative, road velocity to 1e-5 of its peak);
    deterministic roads are the same for every car and are evaluated once.
    """

    def __init__(self, road: Road, n_cars: int) -> None:
        self.road = road
        self.random = isinstance(road, HarmonicISO8608Road)
        self._z: FloatArray | None = None
        self._slope: FloatArray | None = None
        self.n = n_cars

    def reset(self, index: int, rng: np.random.Generator) -> None:
        self.road.reset(rng)
        if self.random:
            z, slope = self.road.grid
            if self._z is None:
                self._z = np.zeros((self.n, z.size), dtype=np.float32)
                self._slope = np.zeros((self.n, z.size), dtype=np.float32)
            self._z[index], self._slope[index] = z, slope

    def sample(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Elevation [m] and vertical velocity [m/s] at times ``t`` of shape (N, K)."""
        if not self.random:
            return self.road.elevation(t), self.road.velocity(t)
        road = self.road
        z, slope = interpolate_periodic(road.speed * t / road.dx, self._z, self._slope, road.dx)
        return z, road.speed * slope


class QuarterCarBatch:
    """N quarter cars of one environment configuration, stepped together as arrays.

    ``backend="fast"`` (default) runs the compiled core for the package's damper classes and
    falls back to numpy for other models; ``backend="numpy"`` always runs the numpy reference.
    """

    def __init__(self, config: EnvConfig, n_cars: int, backend: str = "fast") -> None:
        if backend not in ("fast", "numpy"):
            raise ValueError(f"backend must be 'fast' or 'numpy'; got {backend!r}")
        self.config, self.n = config, int(n_cars)
        self.params, self.damper = config.vehicle, config.damper
        self.h = config.control_period / config.substeps
        self.state = np.zeros((self.n, DAMPER + self.damper.state_size))
        self.keys = np.zeros((self.n, 2), dtype=np.uint64)
        self.out = np.zeros((self.n, OUT_SIZE))
        self.metrics = EpisodeMetrics(
            self.n, self.h, self.params.static_tyre_load, data=self.state[:, METRICS:CACHE]
        )
        road_mode = fast.road_mode(config.road)
        self.filter_road = road_mode == fast.ROAD_FILTER
        self.roads = None if self.filter_road else RoadBatch(config.road, self.n)
        kernels, self.packed = fast.pack(config, self.metrics.sos)
        compiled = backend == "fast" and kernels is not None and self.damper.state_size <= 1
        self._kernel = (kernels[0] if self.n == 1 else kernels[1]) if compiled else None
        self._work = np.zeros((self.n, int(self.packed[fast.SCRATCH]) if compiled else 0))
        # stage inputs from numpy unless the core evaluates the road itself (the numpy path
        # samples the filter road with fast.sample_road)
        in_core = compiled and road_mode != fast.ROAD_INPUTS
        self._numpy_road = not (self.filter_road or in_core)
        self._no_road = np.zeros((self.n, 2, 0))
        self._grids: dict[int, tuple[FloatArray, FloatArray]] = {}
        # one car, road in the core, never refined: step's shortcut straight to the kernel
        self._direct = (
            compiled and self.n == 1 and not self._numpy_road and not self.damper.state_size
        )
        self._advance = self._single_car_step() if self._direct else self._step

    # A copy (copy.deepcopy, pickle) gets its own step shortcut, a closure over this batch's
    # arrays, and its metrics as a view of its own state again (a copied view is not one).
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_advance"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.metrics.data = self.state[:, METRICS:CACHE]
        self._advance = self._single_car_step() if self._direct else self._step

    # ------------------------------------------------------------------ views of the state
    @property
    def x(self) -> FloatArray:
        """(N, 4): body position and velocity, wheel position and velocity [m, m/s]."""
        return self.state[:, 0:4]

    @property
    def z(self) -> FloatArray:
        """(N, k): the damper's internal states."""
        return self.state[:, DAMPER:]

    @property
    def current(self) -> FloatArray:
        return self.state[:, CURRENT]

    @property
    def time(self) -> FloatArray:
        return self.state[:, TIME]

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs the compiled core."""
        return self._kernel is not None

    # ------------------------------------------------------------------ episodes
    def reset(self, index: int | Sequence[int], rng: Generator | Sequence[Generator]) -> None:
        """Cars ``index`` (one or a sequence) at rest at static equilibrium, coil off, t = 0,
        each on a new road drawn from its own generator in ``rng``."""
        indices = np.atleast_1d(np.asarray(index, dtype=np.int64))
        rngs = [rng] if isinstance(rng, Generator) else list(rng)
        if len(rngs) != indices.size:
            raise ValueError(f"need one generator per car; got {len(rngs)} for {indices.size}")
        self.state[indices] = 0.0
        self.state[indices, DAMPER:] = self.damper.initial_state()
        road = self.config.road
        if self.filter_road:
            keys = []
            for generator in rngs:
                road.reset(generator)
                keys.append(road.key)
            nodes = road.first_nodes(keys)
            self.state[indices, ROAD : ROAD + 4] = nodes
            self.state[indices, ROAD + 4] = nodes[:, 1]  # level offset z(0)
            self.keys[indices, 0] = keys
            self.keys[indices, 1] = 0
        else:
            for i, generator in zip(indices, rngs, strict=True):
                self.roads.reset(i, generator)

    def observation_at_rest(self, index: int | Sequence[int]) -> FloatArray:
        """Observations of cars ``index`` as they stand on a level road (after :meth:`reset`):
        shape (5,) for one car, (k, 5) for k."""
        indices = np.atleast_1d(np.asarray(index, dtype=np.int64))
        zero = np.zeros(indices.size)
        x, current = self.x[indices], self.current[indices]
        forces, _ = evaluate(self.params, self.damper, x, self.z[indices], current, zero, zero)
        observations = self._observe(x, forces, zero, current)
        return observations[0] if np.ndim(index) == 0 else observations

    # ------------------------------------------------------------------ stepping
    def step(self, action) -> FloatArray:
        """Advance every car by one control period; returns the output rows (N, OUT_SIZE).

        ``action`` holds one value per car in the configured action mode; out-of-range
        values are clipped and flagged, non-finite ones raise ValueError before anything moves.
        The returned array is the batch's own and is overwritten by the next step.
        """
        status = self._advance(action)
        if status:
            self._fail(status, action)
        return self.out

    def _fail(self, status: int, action) -> None:
        """Raise for a step's non-zero status (-1: a non-finite action, nothing moved)."""
        if status < 0:
            bad = np.asarray(action, dtype=float).ravel()
            raise ValueError(f"actions must be finite; got {bad[~np.isfinite(bad)][:5]}")
        raise FloatingPointError(
            f"the quarter-car state became non-finite at t = {self.time.max():.4f} s; "
            "the integration step is too large for this damper and road"
        )

    def _single_car_step(self):
        """The step of one car whose road is in the core: float32 or float64 actions of shape
        (1,) go straight to the compiled kernel's entry point for their dtype (numba's
        ``Dispatcher.compile`` returns it; calling it skips the argument typing of a
        dispatcher call: 0.13 us instead of 0.3 us for the eight arguments), anything else
        to :meth:`_step`. Returns the kernel's status like :meth:`_step`."""
        kernel, general = self._kernel, self._step
        p, state, keys, road, out, work = (
            self.packed, self.state, self.keys, self._no_road, self.out, self._work
        )  # fmt: skip
        runs: dict[int, object] = {}  # id of the dtype (the two singletons below) -> entry

        def advance(action) -> int:
            if type(action) is np.ndarray and action.shape == (1,):
                run = runs.get(id(action.dtype))
                if run is None and (action.dtype is _F32 or action.dtype is _F64):
                    args = (p, state, keys, road, action, 1, out, work)
                    run = runs[id(action.dtype)] = fast.entry_point(kernel, args)
                if run is not None:
                    return run(p, state, keys, road, action, 1, out, work)
            return general(action)

        return advance

    def _step(self, action) -> int:
        """Validate the actions, then run one period on the compiled core or the numpy path;
        returns the kernels' status (-1: a non-finite action, else the non-finite cars)."""
        if type(action) is np.ndarray and action.dtype in _FLOATS and action.size == self.n:
            actions = action if action.shape == (self.n,) else action.reshape(self.n)
        else:
            actions = np.asarray(action, dtype=float)
            if actions.size != self.n:
                raise ValueError(
                    f"expected {self.n} action value(s), shape "
                    f"{(self.n, 1) if self.n > 1 else (1,)}; got shape {actions.shape}"
                )
            actions = actions.reshape(self.n)
        if not actions.flags.c_contiguous:
            actions = np.ascontiguousarray(actions)
        refine = self.refinement()
        road_in = self._road_inputs(refine) if self._numpy_road else self._no_road
        if self._kernel is not None:
            return self._kernel(
                self.packed, self.state, self.keys, road_in, actions, refine, self.out, self._work
            )
        return self._step_numpy(actions, refine, road_in)

    def refinement(self) -> int:
        """Sub-step refinement for this period: keeps stiffness x step below STIFF_STEP."""
        if not self.damper.state_size:
            return 1
        r = self.params.motion_ratio
        xd = r * (self.x[:, 0] - self.x[:, 2])
        vd = r * (self.x[:, 1] - self.x[:, 3])
        stiffness = self.damper.state_stiffness(xd, vd, self.current)
        return max(1, math.ceil(float(np.max(stiffness)) * self.h / STIFF_STEP))

    def _grid(self, refine: int) -> tuple[FloatArray, FloatArray]:
        """Stage time offsets and coil-current decay factors for ``substeps * refine`` steps."""
        if refine not in self._grids:
            self._grids[refine] = fast.stage_grid(self.config, refine)
        return self._grids[refine]

    def _road_inputs(self, refine: int) -> FloatArray:
        """(N, 2, K) road elevation and velocity at the stage times of this period."""
        z, v = self.roads.sample(self.time[:, None] + self._grid(refine)[0])
        return np.ascontiguousarray(np.stack([z, v], axis=1), dtype=float)

    def _step_numpy(self, actions: FloatArray, refine: int, road_in: FloatArray) -> int:
        """The numpy reference of the compiled period (same outputs, same state updates)."""
        if not np.all(np.isfinite(actions)):
            return -1
        command, clipped = command_from_action(self.config, actions, self.n)
        steps, h, p, damper = self.config.substeps, self.h / refine, self.params, self.damper
        offsets, decay = self._grid(refine)
        if self.filter_road:
            times = self.time[:, None] + offsets
            road_z, road_v = np.empty(times.shape), np.empty(times.shape)
            fast.sample_road(self.packed, self.state, self.keys, times, road_z, road_v)
        else:
            road_z, road_v = road_in[:, 0], road_in[:, 1]
        current = command[:, None] + (self.current - command)[:, None] * decay
        current[:, 0] = self.current  # exactly, as the kernels
        x, z = self.x.copy(), self.z.copy()
        samples = [np.empty((self.n, steps)) for _ in range(5)]
        acc, defl, tyre, bump, outside = samples

        def f(x, z, j):
            forces, rate = evaluate(p, damper, x, z, current[:, j], road_z[:, j], road_v[:, j])
            dx = np.stack(
                [x[:, 1], forces.body_acceleration, x[:, 3], forces.wheel_acceleration], 1
            )
            return dx, rate, forces

        for s in range(steps * refine):
            j = 2 * s
            k1x, k1z, fk = f(x, z, j)
            if s % refine == 0:  # metrics sample at the nominal sub-step rate
                r = s // refine
                acc[:, r] = fk.body_acceleration
                defl[:, r] = x[:, 0] - x[:, 2]
                tyre[:, r] = fk.tyre_load
                bump[:, r] = fk.bump_stop_force != 0
                outside[:, r] = damper.outside_domain(fk.damper_displacement, fk.damper_velocity)
            k2x, k2z, _ = f(x + 0.5 * h * k1x, z + 0.5 * h * k1z, j + 1)
            k3x, k3z, _ = f(x + 0.5 * h * k2x, z + 0.5 * h * k2z, j + 1)
            k4x, k4z, _ = f(x + h * k3x, z + h * k3z, j + 2)
            x = x + (h / 6) * (k1x + 2 * k2x + 2 * k3x + k4x)
            z = z + (h / 6) * (k1z + 2 * k2z + 2 * k3z + k4z)
        end_z, end_v = road_z[:, -1], road_v[:, -1]
        forces = evaluate(p, damper, x, z, current[:, -1], end_z, end_v)[0]
        power = p.coil_resistance * current[:, 0 : -1 : 2 * refine] ** 2
        self.metrics.count_clips(clipped)
        self.metrics.update(acc, defl, tyre, bump, power, outside)
        self.state[:, 0:4], self.state[:, DAMPER:] = x, z
        self.state[:, CURRENT] = current[:, -1]
        self.state[:, TIME] += self.config.control_period
        out = self.out
        load = (tyre - p.static_tyre_load) / p.static_tyre_load
        p_max = p.coil_resistance * damper.current_range[1] ** 2
        raw = (acc**2, defl**2, load**2, power)
        refs = [ref**2 for _, ref in REWARD_TERMS.values()]
        refs[-1] = p_max
        for k, name in enumerate(REWARD_TERMS):
            out[:, TERMS + k] = -self.config.reward_weights[name] * raw[k].mean(axis=1) / refs[k]
        out[:, REWARD] = out[:, TERMS : TERMS + 4].sum(axis=1)
        out[:, OBS : OBS + 5] = self._observe(x, forces, end_z, current[:, -1])
        xd, vd = forces.damper_displacement, forces.damper_velocity
        info = (
            forces.body_acceleration,
            forces.wheel_acceleration,
            x[:, 0] - x[:, 2],
            forces.tyre_load,
            current[:, -1],
            command,
            forces.damper_force,
            damper.outside_domain(xd, vd),
            damper.domain_excess(xd, vd),
            clipped,
            self.time,
        )
        out[:, INFO:] = np.stack(info, axis=1)
        return int(np.count_nonzero(~np.all(np.isfinite(np.concatenate([x, z], 1)), axis=1)))

    def _observe(self, x: FloatArray, forces, road_z: FloatArray, current) -> FloatArray:
        """Observations (n, 5) from states, forces and road, scaled as in OBSERVATIONS."""
        values = {
            "body_acceleration": forces.body_acceleration,
            "wheel_acceleration": forces.wheel_acceleration,
            "suspension_deflection": x[:, 0] - x[:, 2],
            "suspension_velocity": x[:, 1] - x[:, 3],
            "body_velocity": x[:, 1],
            "tyre_deflection": x[:, 2] - road_z,
            "wheel_velocity": x[:, 3],
            "current": np.broadcast_to(current, x.shape[:1]),
        }
        entries = OBSERVATIONS[self.config.observation]
        return np.stack([values[name] / scale for name, _, scale in entries], axis=1)
