"""The half and the full car: their arguments, their batch of cars and their environments.

``gym.make("MRHalfCar-v0")`` and ``gym.make("MRFullCar-v0")`` (and ``gym.make_vec`` of both,
the native vector environment): the body of :mod:`mr_suspension_env.vehicle.body` on two or
four corners, each with its own MR damper, coil and coil lag, ridden by the core's
``body_period`` (:mod:`mr_suspension_env.engine.body_period`). The environments'
documentation is :class:`MRBodyCarEnv`'s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from numpy.random import Generator

from mr_suspension_env.base.jit import compile_announced
from mr_suspension_env.dampers import DamperModel, make_damper
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.dampers.forms import form_name
from mr_suspension_env.engine import body_period as bp
from mr_suspension_env.engine.kernels import kernels
from mr_suspension_env.engine.outputs import observation_table
from mr_suspension_env.engine.params import pack_body
from mr_suspension_env.engine.period import BOUNDS
from mr_suspension_env.envs.quarter_car import MRQuarterCarEnv
from mr_suspension_env.envs.spec import (
    ACTION_MODES,
    _number,
    check_timing,
    check_weights,
    make_config,
)
from mr_suspension_env.envs.vector import MRQuarterCarVectorEnv
from mr_suspension_env.estimation import BatchEstimator, kalman_observation, readings
from mr_suspension_env.metrics import SEAT_ROTATION_FACTORS, comfort_label
from mr_suspension_env.roads import FlatRoad, SpatialRoad, make_road
from mr_suspension_env.roads.tracks import ISO8608Tracks, SameTracks, SidedTracks, TrackRoad
from mr_suspension_env.sensors import SensorSpec, make_sensors
from mr_suspension_env.vehicle.body import X_SIZE
from mr_suspension_env.vehicle.full_car import CORNERS, FullCarParams
from mr_suspension_env.vehicle.half_car import AXLES, HalfCarParams

#: The vehicles: their parameter class and corner names.
KINDS: dict[str, tuple[type, tuple[str, ...]]] = {
    "half": (HalfCarParams, AXLES),
    "full": (FullCarParams, CORNERS),
}
#: How a road lies under the two tracks (``tracks``): "isotropic" two correlated ISO 8608
#: tracks (:class:`~mr_suspension_env.roads.tracks.ISO8608Tracks`; the full car's default on
#: an ISO road), "identical" the road under both (the default otherwise), "left" or "right"
#: the road under one track and the other level.
TRACKS = ("isotropic", "identical", "left", "right")
#: The gyro's white noise and offset [rad/s]: an automotive MEMS rate sensor's noise density of
#: about 0.014 deg/s/sqrt(Hz) over the 100 Hz reading's band (see mr_suspension_env.sensors), and
#: an offset of 0.3 deg/s after calibration (assumed).
GYRO_NOISE, GYRO_OFFSET = 2e-3, 5e-3
#: Margin [m] of road grid past the ride's end, besides two control periods' distance (a car
#: of a vector env due for its next-step autoreset rides one period past its episode).
ROAD_MARGIN = 5.0


@dataclass(frozen=True)
class BodyCarConfig:
    """Validated arguments of a half or full car environment (see :class:`MRBodyCarEnv`)."""

    kind: str
    vehicle: HalfCarParams | FullCarParams
    damper: DamperModel
    road: TrackRoad
    episode_length: float
    control_period: float
    substeps: int
    reward_weights: Mapping[str, float]
    observation: str
    action_mode: str
    sensors: SensorSpec
    gyro_noise: float
    gyro_offset: float

    @property
    def axles(self) -> HalfCarParams:
        return self.vehicle if isinstance(self.vehicle, HalfCarParams) else self.vehicle.axles

    @property
    def corner_names(self) -> tuple[str, ...]:
        return KINDS[self.kind][1]

    @property
    def corners(self) -> int:
        return len(self.corner_names)

    @property
    def max_steps(self) -> int:
        return round(self.episode_length / self.control_period)

    @property
    def track_width(self) -> float:
        """The distance between the wheel tracks [m] (the front track; a half car's: 0)."""
        return self.vehicle.track[0] if isinstance(self.vehicle, FullCarParams) else 0.0

    @property
    def ride_length(self) -> float:
        """The road [m] an episode's front wheels cover, with a margin (:data:`ROAD_MARGIN`)."""
        return self.road.speed * (self.episode_length + 2 * self.control_period) + ROAD_MARGIN


def _tracks(kind, road, road_class, speed, road_kwargs, tracks) -> TrackRoad:
    """The track road of :func:`make_body_config`."""
    if isinstance(road, TrackRoad):
        if road_class is not None or road_kwargs or tracks is not None:
            raise TypeError("road_class, road_kwargs and tracks apply to a named road, not to a "
                            "TrackRoad (which holds its own)")  # fmt: skip
        if kind == "half" and isinstance(road, ISO8608Tracks | SidedTracks):
            raise TypeError("a half car runs on one track: give it SameTracks(road) or the road")
        return road
    if tracks is None:  # the full car's ISO road by name: two correlated tracks
        tracks = "isotropic" if road == "iso8608" and kind == "full" else "identical"
    if tracks not in TRACKS:
        raise ValueError(f"unknown tracks {tracks!r}; choose one of {TRACKS}")
    if kind == "half" and tracks != "identical":
        raise ValueError("a half car runs on one track: tracks must be 'identical'")
    params = dict(road_kwargs or {})
    if "speed" in params:
        raise TypeError("road_kwargs takes no speed: it is an argument of its own")
    if road == "flat" or type(road) is FlatRoad:
        if params or road_class is not None:
            raise TypeError("the flat road takes no road_class or road_kwargs")
        return SidedTracks(None, None, speed=speed)
    if isinstance(road, str):
        if road in ("iso8608", "iso8608_harmonic"):
            params.setdefault("road_class", "C" if road_class is None else road_class)
        elif road_class is not None:
            raise TypeError(f"road_class applies to the ISO 8608 roads only, not {road!r}")
        if tracks == "isotropic":
            if road != "iso8608":
                raise ValueError("tracks='isotropic' takes the road 'iso8608'")
            return ISO8608Tracks(speed=speed, **params)
        if road in ("iso8608", "iso8608_harmonic", "bump", "pothole", "profile"):
            params.setdefault("speed", speed)
        road = make_road(road, **params)
    elif tracks == "isotropic":
        raise ValueError("tracks='isotropic' takes the road 'iso8608' by name (with road_class, "
                         "speed and road_kwargs)")  # fmt: skip
    if not isinstance(road, SpatialRoad):
        raise TypeError(
            f"a half or full car takes a road given over distance (ISO 8608, bump, pothole, "
            f"recorded profile) or a TrackRoad; got {road!r}"
        )
    if tracks == "identical":
        return SameTracks(road)
    return SidedTracks(road, None) if tracks == "left" else SidedTracks(None, road)


def make_body_config(
    kind: str,
    damper: str | DamperModel = "anfis",
    road: str | SpatialRoad | TrackRoad = "iso8608",
    road_class: str | None = None,
    speed: float = 20.0,
    road_kwargs: Mapping[str, Any] | None = None,
    tracks: str | None = None,
    vehicle: HalfCarParams | FullCarParams | None = None,
    episode_length: float = 20.0,
    control_period: float = 0.01,
    substeps: int | None = None,
    reward_weights: Mapping[str, float] | None = None,
    observation: str = "sensors",
    action_mode: str = "normalized",
    sensor_noise: bool | SensorSpec | Mapping[str, Any] = True,
) -> BodyCarConfig:
    """Resolve and check a half (``kind="half"``) or full car's (``"full"``) arguments."""
    if kind not in KINDS:
        raise ValueError(f"unknown vehicle kind {kind!r}; choose one of {sorted(KINDS)}")
    params_class = KINDS[kind][0]
    vehicle = params_class() if vehicle is None else vehicle
    if not isinstance(vehicle, params_class):
        raise TypeError(f"the {kind} car takes a {params_class.__name__}; got {vehicle!r}")
    speed = _number("speed [m/s]", speed)
    episode_length, control_period, substeps = check_timing(episode_length, control_period,
                                                            substeps)  # fmt: skip
    if road_kwargs is not None and not isinstance(road_kwargs, Mapping):
        raise TypeError(f"road_kwargs must be a dict (name: value); got {road_kwargs!r}")
    if observation not in OBSERVATIONS and observation not in ESTIMATED:
        raise ValueError(f"unknown observation mode {observation!r}; choose one of "
                         f"{sorted([*OBSERVATIONS, *ESTIMATED])}")  # fmt: skip
    if action_mode not in ACTION_MODES:
        raise ValueError(f"unknown action_mode {action_mode!r}; choose one of {list(ACTION_MODES)}")
    sensors = make_sensors(sensor_noise)
    exact = sensors == make_sensors(False)
    return BodyCarConfig(
        kind=kind,
        vehicle=vehicle,
        damper=make_damper(damper),
        road=_tracks(kind, road, road_class, speed, road_kwargs, tracks),
        episode_length=episode_length,
        control_period=control_period,
        substeps=substeps,
        reward_weights=check_weights(reward_weights, bp.WEIGHTS),
        observation=observation,
        action_mode=action_mode,
        sensors=sensors,
        gyro_noise=0.0 if exact else GYRO_NOISE,
        gyro_offset=0.0 if exact else GYRO_OFFSET,
    )


def corner_config(config: BodyCarConfig, corner: int, observation: str = "sensors"):
    """The quarter car's configuration of a corner (an EnvConfig): the corner's quarter car
    (:meth:`~mr_suspension_env.vehicle.half_car.HalfCarParams.quarter_car`), the damper, the
    control period, the sensors and, for the Kalman filter's road noise, the road's ISO 8608
    class at its speed (class C for other roads); what a corner's controller and filter are
    designed for."""
    axle = corner if config.kind == "half" else corner // 2
    road = config.road
    roads = [getattr(road, side, None) for side in ("road", "left", "right")]
    road_class = next((r.road_class for r in (road, *roads) if hasattr(r, "road_class")), "C")
    return make_config(damper=config.damper, vehicle=config.axles.quarter_car(axle),
                       road="iso8608", road_class=road_class, speed=road.speed,
                       control_period=config.control_period, substeps=config.substeps,
                       observation=observation, action_mode="physical",
                       sensor_noise=config.sensors)  # fmt: skip


# ------------------------------------------------------------------ observations and info
#: Observation entries per mode: per corner (name, quantity of engine.body_period.BQ, scale),
#: the quarter car's entries of the mode (its names, in its order, at its scales), then the
#: body's.
def _corner_entries(mode: str) -> tuple[tuple[str, str, float], ...]:
    return tuple((name, name, scale) for name, _, scale in observation_table(mode))


OBSERVATIONS: dict[str, tuple[tuple, tuple]] = {
    "sensors": (
        _corner_entries("sensors"),
        (("pitch_rate", "measured_pitch_rate", 0.2), ("roll_rate", "measured_roll_rate", 0.2)),
    ),
    "privileged": (
        _corner_entries("privileged"),
        (("heave_velocity", "heave_velocity", 0.5), ("pitch_rate", "pitch_rate", 0.2),
         ("roll_rate", "roll_rate", 0.2), ("heave_acceleration", "heave_acceleration", 5.0),
         ("pitch_acceleration", "pitch_acceleration", 5.0),
         ("roll_acceleration", "roll_acceleration", 5.0)),
    ),
}  # fmt: skip
#: A corner's entries of the "sensors" mode.
SENSOR_ENTRIES = len(OBSERVATIONS["sensors"][0])
#: Modes the core does not compute, from the one it does: "kalman", a quarter car's Kalman
#: filter on each corner (decentralised: :class:`~mr_suspension_env.estimation.BatchEstimator`
#: designed for the corner's quarter car, on that corner's three sensors), each corner's
#: entries those of the quarter car's "kalman" mode, then the gyro's readings. The filter of
#: the whole linear body (which would use the gyro and the coupling) is not built yet.
ESTIMATED = {"kalman": "sensors"}
#: The quarter car's "kalman" entries, each corner's in the body car's "kalman" mode.
KALMAN_ENTRIES = tuple((name, scale) for name, _, scale in observation_table("kalman"))

#: Info values of every step: per corner (arrays over the corners), then the body's.
CORNER_INFO = ("suspension_deflection", "body_acceleration", "wheel_acceleration", "tyre_force",
               "current", "command", "damper_force", "out_of_domain", "domain_excess")  # fmt: skip
BODY_INFO = ("heave_acceleration", "pitch_acceleration", "roll_acceleration",
             "seat_acceleration", "action_clipped", "time")  # fmt: skip
FLAGS = frozenset({"out_of_domain", "action_clipped"})
#: The episode metrics of a half or full car beyond the quarter car's
#: (:data:`mr_suspension_env.metrics.FIGURES`, which it has too).
BODY_FIGURES = ("vibration_total_value", "pitch_weighted_rms", "roll_weighted_rms")


def observation_names(
    config: BodyCarConfig, mode: str | None = None
) -> tuple[tuple[str, int, float], ...]:
    """The observation entries of ``config`` (or of ``mode``): (name, output column, scale),
    the corners' entries corner by corner (``front_left_deflection``, ...), then the body's (a
    half car has no roll). The "kalman" entries of an estimate have no output column (-1)."""
    mode = config.observation if mode is None else mode
    if mode in ESTIMATED:
        corner_part = [(name, -1, scale) for name, scale in KALMAN_ENTRIES]
        sensors = observation_names(config, ESTIMATED[mode])
        body_part = sensors[len(sensors) - (1 if config.kind == "half" else 2) :]
        entries = [(f"{corner}_{name}", column, scale) for corner in config.corner_names
                   for name, column, scale in corner_part]  # fmt: skip
        return (*entries, *body_part)
    per_corner, per_body = OBSERVATIONS[mode]
    entries = []
    for c, corner in enumerate(config.corner_names):
        entries += [(f"{corner}_{name}", getattr(bp.BQ, q) + c, s) for name, q, s in per_corner]
    for name, q, s in per_body:
        if config.kind == "half" and name.startswith("roll"):
            continue
        entries.append((name, getattr(bp.BQ, q), s))
    return tuple(entries)


def body_spaces(config: BodyCarConfig) -> tuple[spaces.Box, spaces.Box]:
    """Observation and action space of one car (one coil current a corner)."""
    size = len(observation_names(config))
    observation = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
    lo, hi = config.damper.current_range
    if config.action_mode == "normalized":
        lo, hi = -1.0, 1.0
    return observation, spaces.Box(lo, hi, shape=(config.corners,), dtype=np.float32)


# ------------------------------------------------------------------ the batch
class BodyCarBatch:
    """N half or full cars of one configuration, stepped together by the compiled core: the
    state (:data:`~mr_suspension_env.engine.body_period.BS`), each car's road grid, the output
    rows (:data:`~mr_suspension_env.engine.body_period.BQ`)."""

    def __init__(self, config: BodyCarConfig, n_cars: int) -> None:
        self.config, self.n = config, int(n_cars)
        self.p, self.b, width = pack_body(config)
        corners, states = config.corners, config.damper.state_size
        self.state = np.zeros((self.n, bp.BS_SIZE + corners * states))
        self.keys = np.zeros((self.n, bp.BK_SIZE), dtype=np.uint64)
        self.grid = np.zeros((self.n, 2, 2, config.road.nodes(config.ride_length)))
        self.out = np.zeros((self.n, bp.BQ_SIZE))
        self.work = np.zeros((self.n, 1 + corners, width))
        self.observation_names = tuple(name for name, _, _ in observation_names(config))
        core = observation_names(config, ESTIMATED.get(config.observation))
        self._columns = np.array([column for _, column, _ in core])
        self._scales = np.array([scale for _, _, scale in core])
        #: the per-corner Kalman filters of the "kalman" mode (None otherwise)
        self.estimators = None
        if config.observation in ESTIMATED:
            self.estimators = [BatchEstimator(corner_config(config, c), self.n)
                               for c in range(config.corners)]  # fmt: skip
        self._fixed_grid = None if config.road.is_random else self._road_grid()
        self.kernels = kernels(form_name(config.damper))
        self._announce = True

    def _road_grid(self) -> FloatArray:
        config = self.config
        return config.road.grid(config.ride_length, config.track_width)

    def reset(self, index: int | Sequence[int], rng: Generator | Sequence[Generator]) -> None:
        """Cars ``index`` at rest at static equilibrium, coils off, t = 0, each on a new road
        and new sensor offsets drawn from its own generator (road first)."""
        cars = np.atleast_1d(np.asarray(index, dtype=np.int64))
        rngs = [rng] if isinstance(rng, Generator) else list(rng)
        if len(rngs) != cars.size:
            raise ValueError(f"need one generator per car; got {len(rngs)} for {cars.size}")
        config = self.config
        self.state[cars] = 0.0
        self.state[cars, bp.BS_SIZE :] = np.tile(config.damper.initial_state(), config.corners)
        bias = bp.BS.sensor_bias
        for car, generator in zip(cars, rngs, strict=True):
            if self._fixed_grid is None:
                config.road.reset(generator)
                self.grid[car] = self._road_grid()
            else:
                self.grid[car] = self._fixed_grid
            key = int(generator.integers(0, 2**63, dtype=np.int64))
            offsets = config.sensors.offset * generator.standard_normal(
                (config.corners, bp.SENSOR_SIZE)
            )
            gyro = config.gyro_offset * generator.standard_normal(2)
            self.keys[car] = key, 0
            for estimator in self.estimators or ():
                estimator.reset(car)
            self.state[car, bias : bias + bp.SENSOR_SIZE * config.corners] = offsets.ravel()
            self.state[car, bp.BS.gyro_bias : bp.BS.gyro_bias + bp.GYRO_SIZE] = gyro

    def observation_at_rest(self, index: int | Sequence[int]) -> FloatArray:
        """Observations of cars ``index`` at their present state (after a reset: at rest), one
        row per car, or one observation for an integer ``index``."""
        cars = np.atleast_1d(np.asarray(index, dtype=np.int64))
        compile_announced(self.kernels.body_look, self.p, self.b, self.state, self.keys,
                          self.grid, self.out, self.work, cars)  # fmt: skip
        observations = self.observations(cars)
        return observations[0] if np.ndim(index) == 0 else observations

    def observations(self, cars: np.ndarray | slice = slice(None)) -> FloatArray:
        core = self.out[cars][:, self._columns] / self._scales
        if self.estimators is None:
            return core
        width = SENSOR_ENTRIES
        parts = [
            kalman_observation(estimator.x[cars], core[:, c * width : (c + 1) * width])
            for c, estimator in enumerate(self.estimators)
        ]
        return np.hstack([*parts, core[:, self.config.corners * width :]])

    def step(self, actions: FloatArray) -> FloatArray:
        """Advance every car by one control period; ``actions`` (N, corners) in the action
        mode (clipped and counted if outside; non-finite ones raise ValueError before anything
        moves). Returns the output rows (the batch's own array)."""
        actions = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.n, -1)
        args = (self.p, self.b, self.state, self.keys, self.grid, actions, self.out, self.work)
        kernel = self.kernels.body_step_one if self.n == 1 else self.kernels.body_step_many
        if self._announce:
            self._announce = False
            status = compile_announced(kernel, *args)
        else:
            status = kernel(*args)
        if status:
            self._fail(status, actions)
        if self.estimators is not None:
            core = self.out[:, self._columns] / self._scales
            width = SENSOR_ENTRIES
            for c, estimator in enumerate(self.estimators):
                estimator.update(*readings(core[:, c * width : (c + 1) * width]))
        return self.out

    def _fail(self, status: int, actions: FloatArray) -> None:
        if status < 0:
            raise ValueError(f"actions must be finite; got {actions[~np.isfinite(actions)][:5]}")
        time = self.state[:, bp.BS.time].max()
        road_end = (self.grid.shape[3] - 2) * self.config.road.dx / self.config.road.speed
        if time > road_end:
            raise RuntimeError(
                f"the ride outran its road ({road_end:.2f} s of grid): step no further than "
                "episode_length without a reset"
            )
        raise FloatingPointError(
            f"the state of {status} car(s) became non-finite or left the physical bounds "
            f"(|z| < {BOUNDS[0]:g} m, |v| < {BOUNDS[1]:g} m/s, |a| < {BOUNDS[2]:g} m/s^2) by "
            f"t = {time:.4f} s: the integration failed for this damper and road (a smaller "
            "control_period or more substeps may help)"
        )

    def info(self, rows: FloatArray) -> dict[str, Any]:
        """The step's info from output rows: of one car (``rows`` (BQ_SIZE,)) per-corner
        values as (corners,) arrays and the body's as floats; of k cars ((k, BQ_SIZE)) as
        (k, corners) and (k,) arrays."""
        corners = self.config.corners
        rows = rows.copy()  # the info's arrays are views of this copy
        single = rows.ndim == 1
        scalars = rows.tolist() if single else None
        info: dict[str, Any] = {}
        for name in CORNER_INFO:
            at = getattr(bp.BQ, name)
            values = rows[..., at : at + corners]
            info[name] = values != 0.0 if name in FLAGS else values
        for name in BODY_INFO:
            at = getattr(bp.BQ, name)
            value = scalars[at] if single else rows[:, at]
            info[name] = value != 0.0 if name in FLAGS else value
        terms = scalars[bp.BQ.terms :] if single else rows[:, bp.BQ.terms :].T
        info["reward_terms"] = dict(zip(bp.TERMS, terms, strict=True))
        return info

    def episode_metrics(self, car: int) -> dict[str, Any]:
        """Car ``car``'s episode metrics so far: ISO 2631-1 at the seat (Wk-weighted vertical
        RMS ``weighted_rms`` and VDV; We-weighted pitch and roll RMS [rad/s^2]; the vibration
        total value ``vibration_total_value`` = sqrt(a_wz^2 + (0.40 a_w,pitch)^2 +
        (0.63 a_w,roll)^2) [m/s^2] and its comfort label), the RMS over the corners of the
        deflection and of the dynamic tyre load (and each corner's in ``*_corners``), the
        largest deflection, lift-offs and bump-stop contacts of all corners, the coils' mean
        power together, the share of corner samples outside the damper's domain, the clips."""
        row = self.state[car, bp.BS.metrics : bp.BS.metrics + bp.BM_SIZE]
        samples = max(row[bp.BM.samples], 1.0)
        corners = self.config.corners
        h = self.config.control_period / self.config.substeps

        def per_corner(field: str) -> FloatArray:
            return row[getattr(bp.BM, field) : getattr(bp.BM, field) + corners]

        aw = math.sqrt(row[bp.BM.seat_aw2] / samples)
        pitch = math.sqrt(row[bp.BM.pitch_we2] / samples)
        roll = math.sqrt(row[bp.BM.roll_we2] / samples)
        total = math.sqrt(aw**2 + (SEAT_ROTATION_FACTORS["pitch"] * pitch) ** 2
                          + (SEAT_ROTATION_FACTORS["roll"] * roll) ** 2)  # fmt: skip
        d2, tyre2 = per_corner("d2") / samples, per_corner("tyre2") / samples
        return {
            "duration": float(row[bp.BM.samples] * h),
            "weighted_rms": aw,
            "vdv": float((row[bp.BM.seat_aw4] * h) ** 0.25),
            "body_acceleration_rms": math.sqrt(row[bp.BM.seat_acc2] / samples),
            "pitch_weighted_rms": pitch,
            "roll_weighted_rms": roll,
            "vibration_total_value": total,
            "comfort": comfort_label(total),
            "deflection_rms": math.sqrt(d2.mean()),
            "deflection_rms_corners": np.sqrt(d2).tolist(),
            "deflection_max": float(per_corner("max_deflection").max()),
            "dynamic_tyre_load_rms": math.sqrt(tyre2.mean()),
            "dynamic_tyre_load_rms_corners": np.sqrt(tyre2).tolist(),
            "tyre_lift_offs": int(per_corner("lift_offs").sum()),
            "bump_stop_contacts": int(per_corner("contacts").sum()),
            "coil_power_mean": row[bp.BM.power] / samples,
            "out_of_domain_share": row[bp.BM.outside] / (samples * corners),
            "action_clips": int(row[bp.BM.clips]),
        }

    @property
    def x(self) -> FloatArray:
        """Each car's state (N, 14): the body's heave [m], pitch and roll [rad], the wheels'
        heights [m], then their rates (:data:`~mr_suspension_env.vehicle.body.X`)."""
        return self.state[:, bp.BS.x : bp.BS.x + X_SIZE]


# ------------------------------------------------------------------ the environments
class MRBodyCarEnv(MRQuarterCarEnv):
    """A half or a full car on a road, each corner's MR damper coil current set at every step.

    ## Description
    ``MRHalfCar-v0``: the pitch plane, a body with heave and pitch on a front and a rear corner
    (:class:`~mr_suspension_env.vehicle.half_car.HalfCarParams`: one side of the quarter car's
    SUV). ``MRFullCar-v0``: the body with heave, pitch and roll on four corners (front left,
    front right, rear left, rear right; :class:`~mr_suspension_env.vehicle.full_car.
    FullCarParams`), optional anti-roll bars. Every corner is the quarter car's suspension with
    its own damper (the same model: ANFIS by default, LuGre, linear or a user's), its own coil
    and coil lag and its own damper states (:mod:`mr_suspension_env.vehicle.body`). The rear
    wheels run on the front wheels' road a wheelbase later (the same realisation); the full
    car's left and right tracks are two correlated ISO 8608 profiles
    (:mod:`mr_suspension_env.roads.tracks`).

    ## Action Space
    ``Box(-1, 1, (corners,), float32)`` (``action_mode="normalized"``: I = 0.4 (a + 1) A per
    coil) or ``Box(0, 0.8, (corners,), float32)`` in amperes (``"physical"``), the corners in
    the order of the vehicle (front, rear; or front left, front right, rear left, rear right).
    Out-of-range values are clipped and flagged; NaN or infinite ones raise ValueError.

    ## Observation Space
    ``Box(-inf, inf, (k,), float64)``, value / scale, the corners' entries corner by corner
    (named ``<corner>_<entry>``, :attr:`observation_names`), then the body's:

    ``observation="sensors"`` (default): per corner the body accelerometer over the corner
    (5 m/s^2), the hub accelerometer (50 m/s^2), the height sensor (0.05 m) and its rate over
    the step (0.5 m/s), the coil current (0.8 A); then the gyro's pitch rate (0.2 rad/s) and,
    on the full car, roll rate. Noise and offsets as the quarter car's sensors
    (:mod:`mr_suspension_env.sensors`), the gyro's :data:`GYRO_NOISE`, :data:`GYRO_OFFSET`;
    ``sensor_noise=False`` reads exactly.

    ``observation="privileged"``: per corner the deflection (0.05 m), the body's vertical
    velocity over the corner (0.5 m/s), the tyre deflection (0.01 m), the wheel velocity
    (1 m/s), the body's and the wheel's vertical accelerations (5, 50 m/s^2), the current
    (0.8 A): the quarter car's "privileged" entries; then heave velocity (0.5 m/s), pitch and
    roll rates (0.2 rad/s), heave (5 m/s^2), pitch and roll (5 rad/s^2) accelerations (no roll
    on the half car). True values, for reference controllers.

    ## Rewards
    Named terms (``info["reward_terms"]``, weights by ``reward_weights``), each -weight x its
    mean over the step's samples (:data:`~mr_suspension_env.engine.body_period.TERMS`):
    ``comfort`` (the seat's Wk-weighted vertical acceleration squared, weight 1),
    ``pitch_comfort`` and ``roll_comfort`` (the We-weighted pitch and roll accelerations times
    ISO 2631-1's seat axis factors 0.40 and 0.63 m/rad, squared, weight 1: the three sum to
    the square of the vibration total value), ``rattle`` (the corners' mean of
    (deflection / 20 mm)^2, 0.3), ``road_holding`` (of (dynamic tyre load / 30 %)^2, 0.3),
    ``energy`` (coil power over its largest, 0).

    ## Starting State, Episode End
    At rest at static equilibrium, coils off, at the start of a new road (which starts level;
    the rear wheels on level road until they reach it). Truncation after ``episode_length``
    seconds, with ``info["episode_metrics"]`` (:meth:`BodyCarBatch.episode_metrics`).

    ## Arguments
    ``damper``, ``road`` (a name of :func:`mr_suspension_env.roads.make_road` given over
    distance: "iso8608" (default), "bump", "pothole", "profile", or "flat"; a SpatialRoad; a
    :class:`~mr_suspension_env.roads.tracks.TrackRoad`), ``road_class``, ``speed``,
    ``road_kwargs``, ``tracks`` (:data:`TRACKS`: "isotropic", the full car's default on an ISO
    road, "identical", "left", "right"), ``vehicle`` (a HalfCarParams or FullCarParams),
    ``episode_length``, ``control_period``, ``substeps``, ``reward_weights``, ``observation``,
    ``action_mode``, ``sensor_noise``. Unknown keywords raise TypeError.

    ## Info
    Every step, per corner (arrays over the corners): ``suspension_deflection`` [m], the body's
    (over the corner) and the wheel's ``body_acceleration``, ``wheel_acceleration`` [m/s^2],
    ``tyre_force`` [N],
    ``current``, ``command`` [A], ``damper_force`` [N], ``out_of_domain``, ``domain_excess``;
    and ``heave_acceleration`` [m/s^2], ``pitch_acceleration``, ``roll_acceleration``
    [rad/s^2], ``seat_acceleration`` [m/s^2], ``action_clipped``, ``time`` [s],
    ``reward_terms``.

    ## Version History
    * v0: initial release.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}
    kind: ClassVar[str] = "full"

    def _build(self, kwargs: dict[str, Any]) -> None:
        self.config = make_body_config(self.kind, **kwargs)
        self.observation_space, self.action_space = body_spaces(self.config)
        self.action_shapes = (self.action_space.shape,)
        self.batch = BodyCarBatch(self.config, 1)
        self.observation_names = self.batch.observation_names

    def _outputs(self, row: FloatArray) -> tuple[float, dict[str, Any]]:
        return float(row[bp.BQ.reward]), self.batch.info(row)


class MRHalfCarEnv(MRBodyCarEnv):
    __doc__ = MRBodyCarEnv.__doc__
    kind = "half"


class MRFullCarEnv(MRBodyCarEnv):
    __doc__ = MRBodyCarEnv.__doc__
    kind = "full"


class MRBodyCarVectorEnv(MRQuarterCarVectorEnv):
    """``num_envs`` half or full cars with the arguments of :class:`MRBodyCarEnv`; results equal
    single environments seeded ``seed, seed + 1, ...``; the quarter car's vector environment
    (seeds, next-step autoreset, ``reset_cars``) over the body car's batch."""

    kind: ClassVar[str] = "full"

    def _build(self, kwargs: dict[str, Any]) -> None:
        self.config = make_body_config(self.kind, **kwargs)
        self.single_observation_space, self.single_action_space = body_spaces(self.config)
        self.batch = BodyCarBatch(self.config, self.num_envs)
        self.observation_names = self.batch.observation_names

    def _outputs(self, out: FloatArray) -> tuple[FloatArray, dict[str, Any]]:
        return out[:, bp.BQ.reward].copy(), self.batch.info(out)


class MRHalfCarVectorEnv(MRBodyCarVectorEnv):
    __doc__ = MRBodyCarVectorEnv.__doc__
    kind = "half"


class MRFullCarVectorEnv(MRBodyCarVectorEnv):
    __doc__ = MRBodyCarVectorEnv.__doc__
    kind = "full"
