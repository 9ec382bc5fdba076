"""What the single and the vector environment share: arguments, spaces, observations, reward."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from mr_suspension_env.dampers import DamperModel, make_damper
from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.roads import Road, make_road
from mr_suspension_env.vehicle import QuarterCarParams

#: Observation entries per mode: (name, unit, scale). The observation is value / scale.
OBSERVATIONS: dict[str, tuple[tuple[str, str, float], ...]] = {
    "sensors": (
        ("body_acceleration", "m/s^2", 5.0),
        ("wheel_acceleration", "m/s^2", 50.0),
        ("suspension_deflection", "m", 0.05),
        ("suspension_velocity", "m/s", 0.5),
        ("current", "A", 0.8),
    ),
    "full": (
        ("suspension_deflection", "m", 0.05),
        ("body_velocity", "m/s", 0.5),
        ("tyre_deflection", "m", 0.01),
        ("wheel_velocity", "m/s", 1.0),
        ("current", "A", 0.8),
    ),
}
ACTION_MODES = ("normalized", "physical")

#: Reward terms: name -> (default weight, reference value). Each term is -(quantity / ref)^2
#: averaged over the sub-steps of the control period (energy: -P / P_max, not squared).
REWARD_TERMS: dict[str, tuple[float, float]] = {
    "comfort": (1.0, 2.0),  # body acceleration, reference 2 m/s^2
    "rattle": (0.5, 0.02),  # suspension deflection, reference 20 mm
    "road_holding": (0.5, 0.3),  # dynamic tyre load over static load, reference 30 %
    "energy": (0.0, 1.0),  # coil power over its maximum R * (0.8 A)^2
}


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

    @property
    def max_steps(self) -> int:
        return round(self.episode_length / self.control_period)


def make_config(
    damper: str | DamperModel = "anfis",
    road: str | Road = "iso8608",
    road_class: str | None = None,
    speed: float = 20.0,
    road_kwargs: Mapping[str, Any] | None = None,
    vehicle: QuarterCarParams | None = None,
    episode_length: float = 20.0,
    control_period: float = 0.01,
    substeps: int | None = None,
    reward_weights: Mapping[str, float] | None = None,
    observation: str = "sensors",
    action_mode: str = "normalized",
) -> EnvConfig:
    """Resolve and check the environment's keyword arguments."""
    road_params = dict(road_kwargs or {})
    if isinstance(road, str):
        iso = road in ("iso8608", "iso8608_harmonic")
        if iso:
            road_params.setdefault("road_class", road_class or "C")
        elif road_class is not None:
            raise TypeError(f"road_class applies to the ISO 8608 roads only, not {road!r}")
        if iso or road in ("bump", "pothole", "profile"):
            road_params.setdefault("speed", speed)
        if road == "iso8608_harmonic":
            # one stored realisation per episode, as long as the drive (memory N x length)
            road_params.setdefault("length", max(100.0, speed * episode_length + 50.0))
    resolved_road = make_road(road, **road_params)
    if observation not in OBSERVATIONS:
        raise ValueError(
            f"unknown observation mode {observation!r}; choose one of {sorted(OBSERVATIONS)}"
        )
    if action_mode not in ACTION_MODES:
        raise ValueError(f"unknown action_mode {action_mode!r}; choose one of {list(ACTION_MODES)}")
    weights = {name: default for name, (default, _) in REWARD_TERMS.items()}
    for name, value in (reward_weights or {}).items():
        if name not in REWARD_TERMS:
            raise ValueError(f"unknown reward term {name!r}; the terms are {sorted(REWARD_TERMS)}")
        if not math.isfinite(value):
            raise ValueError(f"reward weight {name} must be finite; got {value}")
        weights[name] = float(value)
    if not (episode_length > 0 and control_period > 0 and episode_length >= control_period):
        raise ValueError(
            f"need 0 < control_period <= episode_length [s]; got {control_period}, {episode_length}"
        )
    if substeps is None:
        substeps = max(1, math.ceil(control_period / 2e-3 - 1e-9))  # RK4 steps <= 2 ms
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"substeps must be a positive integer; got {substeps}")
    return EnvConfig(
        damper=make_damper(damper),
        road=resolved_road,
        vehicle=vehicle or QuarterCarParams(),
        episode_length=float(episode_length),
        control_period=float(control_period),
        substeps=int(substeps),
        reward_weights=weights,
        observation=observation,
        action_mode=action_mode,
    )


def single_spaces(config: EnvConfig) -> tuple[spaces.Box, spaces.Box]:
    """Observation and action space of one car."""
    size = len(OBSERVATIONS[config.observation])
    observation = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
    lo, hi = config.damper.current_range
    if config.action_mode == "normalized":
        action = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    else:
        action = spaces.Box(lo, hi, shape=(1,), dtype=np.float32)
    return observation, action


def command_from_action(config: EnvConfig, action: Any, n: int) -> tuple[FloatArray, FloatArray]:
    """Coil command [A] for ``n`` cars (``n`` values), and which actions were out of range
    (then clipped); the compiled core does the same per car."""
    a = np.asarray(action, dtype=float).reshape(n)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"actions must be finite; got {a[~np.isfinite(a)][:5]}")
    lo, hi = config.damper.current_range
    bounds = (-1.0, 1.0) if config.action_mode == "normalized" else (lo, hi)
    clipped = (a < bounds[0]) | (a > bounds[1])
    a = np.clip(a, *bounds)
    if config.action_mode == "normalized":
        a = lo + (a + 1.0) * 0.5 * (hi - lo)
    return a, clipped
