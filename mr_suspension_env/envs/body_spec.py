"""The half and the full car's arguments (:func:`make_body_config`), their roads by name, the
observation and info tables and the spaces; what the batch and the environments of
:mod:`mr_suspension_env.envs.body_car` share (as :mod:`.spec` is the quarter car's)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from mr_suspension_env.base.arguments import check_keywords
from mr_suspension_env.dampers import DamperModel, make_damper
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine import body_records as bp
from mr_suspension_env.engine.outputs import PREVIEW_SCALE, observation_table
from mr_suspension_env.envs.spec import (
    ACTION_MODES,
    _number,
    box_spaces,
    check_timing,
    check_weights,
    make_config,
    named_road_params,
)
from mr_suspension_env.estimation import DESIGN_ROAD_CLASS
from mr_suspension_env.roads import FlatRoad, SpatialRoad, make_road
from mr_suspension_env.roads.tracks import ISO8608Tracks, SameTracks, SidedTracks, TrackRoad
from mr_suspension_env.sensors import PreviewSpec, SensorSpec, make_preview, make_sensors
from mr_suspension_env.vehicle import body, full_car, half_car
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
    #: the road-preview sensor of every wheel (None: none)
    preview: PreviewSpec | None = None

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
    def coordinates(self) -> int:
        """The body's degrees of freedom: heave and pitch, and roll on the full car."""
        return 2 if self.kind == "half" else 3

    @property
    def levers(self) -> FloatArray:
        """(corners, coordinates): how far each corner moves per unit of the body's heave,
        pitch (and roll): (1, -x_i, y_i)."""
        block = body.pack(self.vehicle)
        return np.array([block[body.corner(c) + body.CORNER.lever :][: self.coordinates]
                         for c in range(self.corners)])  # fmt: skip

    @property
    def wheel_tracks(self) -> tuple[np.ndarray, FloatArray]:
        """(corners,) each corner's wheel track (0 left, 1 right) and how far [m] its wheel runs
        behind the front axle: where on the road grid it meets the road, and when."""
        block = body.pack(self.vehicle)
        corners = [body.corner(c) for c in range(self.corners)]
        return (np.array([int(block[k + body.CORNER.track]) for k in corners]),
                np.array([block[k + body.CORNER.behind] for k in corners]))  # fmt: skip

    def linear_state_space(self, damping: float = 0.0) -> tuple[FloatArray, ...]:
        """The vehicle's linear model (A, B, C, D) with a linear damper of ``damping``
        [N s/m, damper axis] on every corner (:func:`~mr_suspension_env.vehicle.half_car.
        linear_state_space`, :func:`~mr_suspension_env.vehicle.full_car.linear_state_space`)."""
        model = half_car if self.kind == "half" else full_car
        return model.linear_state_space(self.vehicle, (damping,) * self.corners)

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

    @property
    def preview_reach(self) -> float:
        """How far [m] the preview sensor reads ahead of the front wheels (0 without one)."""
        return 0.0 if self.preview is None else self.road.speed * self.preview.horizon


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
        params = named_road_params(road, road_class, speed, params)
        if tracks == "isotropic":
            if road != "iso8608":
                raise ValueError("tracks='isotropic' takes the road 'iso8608'")
            return ISO8608Tracks(**params)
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


def body_config_of(kind: str, kwargs: Mapping[str, Any]) -> BodyCarConfig:
    """``make_body_config(kind, **kwargs)`` for the environments: an unknown argument is a
    TypeError that names the environment and the arguments it takes."""
    check_keywords(make_body_config, kwargs, f"the {kind} car (MR{kind.title()}Car-v0)")
    return make_body_config(kind, **kwargs)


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
    preview: bool | PreviewSpec | Mapping[str, Any] | None = None,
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
        preview=make_preview(preview),
    )


def corner_config(config: BodyCarConfig, corner: int, observation: str = "sensors"):
    """The quarter car's configuration of a corner (an EnvConfig): the corner's quarter car
    (:meth:`~mr_suspension_env.vehicle.half_car.HalfCarParams.quarter_car`), the damper, the
    control period, the sensors and, for the Kalman filter's road noise, the road's ISO 8608
    class at its speed (class C for other roads); what a corner's controller and filter are
    designed for."""
    axle = corner if config.kind == "half" else corner // 2
    road = config.road
    road_class = road.iso_road.road_class if road.iso_road is not None else DESIGN_ROAD_CLASS
    return make_config(damper=config.damper, vehicle=config.axles.quarter_car(axle),
                       road="iso8608", road_class=road_class, speed=road.speed,
                       control_period=config.control_period, substeps=config.substeps,
                       observation=observation, action_mode="physical",
                       sensor_noise=config.sensors)  # fmt: skip


# ------------------------------------------------------------------ observations and info
#: Observation entries per mode: per corner (name, quantity of engine.body_records.BQ, scale),
#: the quarter car's entries of the mode (its names, in its order, at its scales), then the
#: body's.
def _corner_entries(mode: str) -> tuple[tuple[str, str, float], ...]:
    return tuple((name, name, scale) for name, _, scale in observation_table(mode))


_BODY_RATES = (("heave_velocity", "heave_velocity", 0.5), ("pitch_rate", "pitch_rate", 0.2),
               ("roll_rate", "roll_rate", 0.2))  # fmt: skip
OBSERVATIONS: dict[str, tuple[tuple, tuple]] = {
    "sensors": (
        _corner_entries("sensors"),
        (("measured_pitch_rate", "measured_pitch_rate", 0.2),
         ("measured_roll_rate", "measured_roll_rate", 0.2)),
    ),
    # the true state of the linear model, per corner the quarter car's "full" entries
    "full": (_corner_entries("full"), _BODY_RATES),
    "privileged": (
        _corner_entries("privileged"),
        (*_BODY_RATES, ("heave_acceleration", "heave_acceleration", 5.0),
         ("pitch_acceleration", "pitch_acceleration", 5.0),
         ("roll_acceleration", "roll_acceleration", 5.0)),
    ),
}  # fmt: skip
#: A corner's entries of the "sensors" mode.
SENSOR_ENTRIES = len(OBSERVATIONS["sensors"][0])
#: Modes the core does not compute, from the one it does (the sensors' readings), each
#: corner's entries those of the quarter car's "kalman" mode:
#:
#: * "kalman": a quarter car's Kalman filter on each corner (decentralised:
#:   :func:`~mr_suspension_env.estimation.quarter_car_estimator` designed for the corner's
#:   quarter car, on that corner's three sensors), then the gyro's readings;
#: * "kalman-body": the filter of the whole linear body on every sensor and the gyro
#:   (:mod:`mr_suspension_env.body_estimation`), then its estimates of the body's rates
#:   (``heave_velocity``, ``pitch_rate``, ``roll_rate``, the names of the "full" mode) and
#:   the gyro's readings.
ESTIMATED = {"kalman": "sensors", "kalman-body": "sensors"}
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


def observation_names(config: BodyCarConfig) -> tuple[tuple[str, int, float], ...]:
    """The observation entries of ``config``: (name, output column, scale), the corners'
    entries corner by corner (``front_left_measured_deflection``, ...), then the body's (a
    half car has no roll), then with the preview sensor its readings ahead of each wheel
    (``front_left_road_ahead_0``, ... at the times of ``PreviewSpec.times``, corner by
    corner). Entries the core does not compute (estimates, preview) have no column (-1)."""
    entries = mode_entries(config, config.observation)
    if config.preview is None:
        return entries
    ahead = [(f"{corner}_road_ahead_{j}", -1, PREVIEW_SCALE) for corner in config.corner_names
             for j in range(config.preview.points)]  # fmt: skip
    return (*entries, *ahead)


def mode_entries(config: BodyCarConfig, mode: str) -> tuple[tuple[str, int, float], ...]:
    """The entries of the observation ``mode`` (:func:`observation_names` without the
    preview)."""
    if mode in ESTIMATED:
        corner_part = [(name, -1, scale) for name, scale in KALMAN_ENTRIES]
        sensors = mode_entries(config, ESTIMATED[mode])
        body_part = sensors[config.corners * SENSOR_ENTRIES :]  # the gyro's, after the corners
        if mode == "kalman-body":
            body_part = (*((name, -1, scale) for name, _, scale in body_rates(config)),
                         *body_part)  # fmt: skip
        entries = [(f"{corner}_{name}", column, scale) for corner in config.corner_names
                   for name, column, scale in corner_part]  # fmt: skip
        return (*entries, *body_part)
    per_corner, per_body = OBSERVATIONS[mode]
    entries = []
    for c, corner in enumerate(config.corner_names):
        entries += [(f"{corner}_{name}", getattr(bp.BQ, q) + c, s) for name, q, s in per_corner]
    for name, q, s in per_body:
        if config.kind == "half" and "roll_" in name:
            continue
        entries.append((name, getattr(bp.BQ, q), s))
    return tuple(entries)


def body_rates(config: BodyCarConfig) -> tuple[tuple[str, str, float], ...]:
    """The body's rates of ``config`` as observation entries (name, quantity, scale): heave
    and pitch, and roll on the full car."""
    return _BODY_RATES[: 2 if config.kind == "half" else 3]


def body_spaces(config: BodyCarConfig) -> tuple[spaces.Box, spaces.Box]:
    """Observation and action space of one car (one coil current a corner)."""
    return box_spaces(len(observation_names(config)), config.corners, config)
