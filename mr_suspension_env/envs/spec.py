"""What the single and the vector environment share: their arguments (:func:`make_config`), the
spaces and the action check.

The tables of observation entries, reward terms and info values are the engine's
(:mod:`mr_suspension_env.engine.outputs`); they are importable from here too.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from mr_suspension_env.base.arguments import check_keywords
from mr_suspension_env.dampers import AnfisDamper, DamperModel, compiled_form, make_damper
from mr_suspension_env.engine.outputs import (
    ESTIMATED_OBSERVATIONS,
    FLAGS,
    INFO_KEYS,
    OBSERVATIONS,
    REWARD_TERMS,
    OutputLayout,
    OutputTables,
    RewardTerm,
    core_mode,
    observation_table,
)
from mr_suspension_env.envs.randomisation import Randomisation, make_randomisation
from mr_suspension_env.roads import Road, make_road
from mr_suspension_env.sensors import PreviewSpec, SensorSpec, make_preview, make_sensors
from mr_suspension_env.vehicle import QuarterCarParams, make_vehicle

ACTION_MODES = ("normalized", "physical")
#: Settings beyond these could not finish: the shortest control period [s], the most control
#: periods an episode and RK4 steps a period.
MIN_CONTROL_PERIOD, MAX_STEPS, MAX_SUBSTEPS = 1e-4, 10**7, 1000


@dataclass(frozen=True)
class EnvConfig:
    """Validated environment arguments (see :class:`MRQuarterCarEnv` for their meaning)."""

    damper: DamperModel
    road: Road
    vehicle: QuarterCarParams
    episode_length: float
    control_period: float
    substeps: int
    reward_weights: Mapping[str, float]
    observation: str
    action_mode: str
    sensors: SensorSpec
    preview: PreviewSpec | None = None
    randomise: Randomisation | None = None

    @property
    def max_steps(self) -> int:
        return round(self.episode_length / self.control_period)


def config_of(kwargs: Mapping[str, Any]) -> EnvConfig:
    """``make_config(**kwargs)`` for the environments: an unknown argument is a TypeError that
    names the environment and the arguments it takes."""
    check_keywords(make_config, kwargs, "the quarter car (MRQuarterCar-v0)")
    return make_config(**kwargs)


def make_config(
    damper: str | DamperModel = "anfis",
    road: str | Road = "iso8608",
    road_class: str | None = None,
    speed: float = 20.0,
    road_kwargs: Mapping[str, Any] | None = None,
    vehicle: str | QuarterCarParams | None = None,
    episode_length: float = 20.0,
    control_period: float = 0.01,
    substeps: int | None = None,
    reward_weights: Mapping[str, float] | None = None,
    observation: str = "sensors",
    action_mode: str = "normalized",
    sensor_noise: bool | SensorSpec | Mapping[str, Any] = True,
    preview: bool | PreviewSpec | Mapping[str, Any] | None = None,
    randomise: bool | Randomisation | Mapping[str, Any] | None = None,
) -> EnvConfig:
    """Resolve and check the environment's keyword arguments."""
    speed = _number("speed [m/s]", speed)
    episode_length, control_period, substeps = check_timing(
        episode_length, control_period, substeps
    )
    for name, value in (("road_kwargs", road_kwargs), ("reward_weights", reward_weights)):
        if value is not None and not isinstance(value, Mapping):
            raise TypeError(f"{name} must be a dict (name: value); got {value!r}")
    resolved_road = _road(road, road_class, speed, road_kwargs, episode_length)
    if observation not in OBSERVATIONS and observation not in ESTIMATED_OBSERVATIONS:
        modes = sorted(OBSERVATIONS) + sorted(ESTIMATED_OBSERVATIONS)
        raise ValueError(f"unknown observation mode {observation!r}; choose one of {modes}")
    if action_mode not in ACTION_MODES:
        raise ValueError(f"unknown action_mode {action_mode!r}; choose one of {list(ACTION_MODES)}")
    weights = check_weights(reward_weights, {n: t.weight for n, t in REWARD_TERMS.items()})
    resolved_damper = make_damper(damper)
    _warn_if_active(resolved_damper)
    config = EnvConfig(
        damper=resolved_damper,
        road=resolved_road,
        vehicle=make_vehicle(vehicle),
        episode_length=episode_length,
        control_period=control_period,
        substeps=substeps,
        reward_weights=weights,
        observation=observation,
        action_mode=action_mode,
        sensors=make_sensors(sensor_noise),
        preview=make_preview(preview),
        randomise=make_randomisation(randomise),
    )
    if config.randomise is not None:
        config.randomise.check(config)
    return config


def check_timing(
    episode_length: Any, control_period: Any, substeps: Any
) -> tuple[float, float, int]:
    """(episode_length [s], control_period [s], substeps) checked; ``substeps`` None gives RK4
    steps of at most 2 ms."""
    episode_length = _number("episode_length [s]", episode_length)
    control_period = _number("control_period [s]", control_period)
    if not (episode_length > 0 and control_period > 0 and episode_length >= control_period):
        raise ValueError(
            f"need 0 < control_period <= episode_length [s]; got {control_period}, {episode_length}"
        )
    if control_period < MIN_CONTROL_PERIOD or episode_length / control_period > MAX_STEPS:
        raise ValueError(
            f"need control_period >= {MIN_CONTROL_PERIOD:g} s and at most {MAX_STEPS:.0e} steps "
            f"an episode; got control_period={control_period}, episode_length={episode_length}"
        )
    if substeps is None:
        substeps = max(1, math.ceil(control_period / 2e-3 - 1e-9))  # RK4 steps <= 2 ms
    if (
        isinstance(substeps, bool)
        or not isinstance(substeps, int | float | np.integer | np.floating)
        or not math.isfinite(substeps)
        or int(substeps) != substeps
        or not 1 <= substeps <= MAX_SUBSTEPS
    ):
        raise ValueError(f"substeps must be an integer from 1 to {MAX_SUBSTEPS}; got {substeps!r}")
    return episode_length, control_period, int(substeps)


def check_weights(reward_weights: Mapping[str, Any] | None, defaults: dict[str, float]) -> dict:
    """The reward weights: ``defaults`` (term: weight) with ``reward_weights`` applied, each a
    finite number of a known term."""
    if reward_weights is not None and not isinstance(reward_weights, Mapping):
        raise TypeError(f"reward_weights must be a dict (name: value); got {reward_weights!r}")
    weights = dict(defaults)
    for name, value in (reward_weights or {}).items():
        if name not in defaults:
            raise ValueError(f"unknown reward term {name!r}; the terms are {sorted(defaults)}")
        if not math.isfinite(_number(f"reward weight {name}", value)):
            raise ValueError(f"reward weight {name} must be finite; got {value}")
        weights[name] = float(value)
    return weights


def named_road_params(
    road: str, road_class: str | None, speed: float, params: Mapping[str, Any]
) -> dict[str, Any]:
    """The arguments of the road named ``road``: ``params`` with the ISO 8608 class (default
    "C") and the speed where the road takes them; TypeError for a class given to a road that
    has none."""
    params = dict(params)
    iso = road in ("iso8608", "iso8608_harmonic")
    if iso:
        params.setdefault("road_class", "C" if road_class is None else road_class)
    elif road_class is not None:
        raise TypeError(f"road_class applies to the ISO 8608 roads only, not {road!r}")
    if iso or road in ("bump", "pothole", "profile"):
        params.setdefault("speed", speed)
    return params


def _road(
    road: str | Road,
    road_class: str | None,
    speed: float,
    road_kwargs: Mapping[str, Any] | None,
    episode_length: float,
) -> Road:
    """The road of :func:`make_config`: a name gets the class and speed where they apply."""
    road_params = dict(road_kwargs or {})
    if isinstance(road, str):
        road_params = named_road_params(road, road_class, speed, road_params)
        if road == "iso8608_harmonic":
            # one stored realisation per episode, as long as the drive (memory N x length)
            road_params.setdefault("length", max(100.0, speed * episode_length + 50.0))
    return make_road(road, **road_params)


def check_action(action: Any, shapes: tuple[tuple[int, ...], ...]) -> np.ndarray:
    """``action`` as a float array if it is numbers of one of ``shapes``, else TypeError or
    ValueError naming what is expected (float32 actions of the first shape)."""
    if type(action) is np.ndarray and action.dtype.kind == "f" and action.shape in shapes:
        return action  # the usual action, checked without building the messages
    expected = f"shape {shapes[0]}, dtype float32 (numbers)"
    if action is None or isinstance(action, str | bytes | bool | np.bool_):
        raise TypeError(f"an action must be numbers of {expected}; got {action!r}")
    values = np.asarray(action)
    if values.dtype.kind not in "iuf":
        raise TypeError(f"an action must be numbers of {expected}; got dtype {values.dtype}")
    if values.shape not in shapes:
        raise ValueError(f"expected an action of {expected}; got shape {values.shape}")
    return values.astype(np.float64, copy=False)


def _number(name: str, value: Any) -> float:
    """``value`` as a finite float, or TypeError (not a number) or ValueError (not finite)
    naming the argument."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a number; got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite; got {value!r}")
    return float(value)


#: Coarse passivity margins [N s/m] of the ANFIS networks seen, by their packed parameters.
_MARGINS: dict[bytes, float] = {}


def _warn_if_active(damper: DamperModel) -> None:
    """Warn when an ANFIS damper can inject energy (a negative passivity margin on a coarse
    grid of its training ring: 73 angles, 5 radii, 9 currents, 40 ms; ``fit-anfis`` checks a
    finer one). Checked once per network a process sees, not once per environment."""
    if not isinstance(damper, AnfisDamper):
        return
    key = compiled_form(damper).pack(damper)[0].tobytes()
    if key in _MARGINS:
        return
    margin = _MARGINS[key] = damper.passivity_margin(73, 5, 9)
    if margin <= 0:
        warnings.warn(
            f"this ANFIS damper's passivity margin is {margin:.0f} N s/m: "
            "somewhere on its training ring F(d, v) <= F(d, -v), so some constant-current "
            "cycles inject energy, which an agent can exploit; retrain it (longer, fewer MFs "
            "or more data) before trusting results",
            stacklevel=3,
        )


def single_spaces(config: EnvConfig) -> tuple[spaces.Box, spaces.Box]:
    """Observation and action space of one car."""
    return box_spaces(len(observation_table(config.observation, config.preview)), 1, config)


def box_spaces(observations: int, currents: int, config: Any) -> tuple[spaces.Box, spaces.Box]:
    """The observation space of ``observations`` entries and the action space of ``currents``
    coil currents in the configuration's action mode (a vehicle's configuration: its damper
    and ``action_mode``)."""
    observation = spaces.Box(-np.inf, np.inf, shape=(observations,), dtype=np.float64)
    lo, hi = config.damper.current_range
    if config.action_mode == "normalized":
        lo, hi = -1.0, 1.0
    return observation, spaces.Box(lo, hi, shape=(currents,), dtype=np.float32)


__all__ = [
    "ACTION_MODES",
    "ESTIMATED_OBSERVATIONS",
    "FLAGS",
    "INFO_KEYS",
    "OBSERVATIONS",
    "REWARD_TERMS",
    "EnvConfig",
    "OutputLayout",
    "OutputTables",
    "RewardTerm",
    "box_spaces",
    "check_action",
    "check_timing",
    "check_weights",
    "core_mode",
    "make_config",
    "named_road_params",
    "observation_table",
    "single_spaces",
]
