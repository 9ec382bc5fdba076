"""What the single and the vector environment share: arguments, spaces, and the tables of
observation entries, reward terms and info values.

The tables drive the compiled core: each entry names a quantity of
:data:`mr_suspension_env.core.observe.QUANTITIES`, and :func:`mr_suspension_env.core.params.pack`
turns the tables into the index arrays the kernels gather from. Adding an observation mode, a
reward term or an info value made of those quantities is an edit of a table here (or, at run
time, of the dicts themselves, before the environment is made); a new quantity is one line in
:func:`mr_suspension_env.core.observe.quantities`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces

from mr_suspension_env.dampers import DamperModel, make_damper
from mr_suspension_env.roads import Road, make_road
from mr_suspension_env.sensors import SensorSpec, make_sensors
from mr_suspension_env.vehicle import QuarterCarParams, make_vehicle

#: The state of mr_suspension_env.vehicle.linear_state_space as observation entries.
_STATE = (
    ("suspension_deflection", "m", 0.05),
    ("body_velocity", "m/s", 0.5),
    ("tyre_deflection", "m", 0.01),
    ("wheel_velocity", "m/s", 1.0),
)
_CURRENT = (("current", "A", 0.8),)  # the actual coil current, from the current driver

#: Observation entries per mode: (name, unit, scale). The observation is value / scale.
OBSERVATIONS: dict[str, tuple[tuple[str, str, float], ...]] = {
    # what the car's sensors read (mr_suspension_env.sensors)
    "sensors": (
        ("measured_body_acceleration", "m/s^2", 5.0),
        ("measured_wheel_acceleration", "m/s^2", 50.0),
        ("measured_deflection", "m", 0.05),
        ("measured_deflection_rate", "m/s", 0.5),
        *_CURRENT,
    ),
    "full": (*_STATE, *_CURRENT),
    # the true state and accelerations, for reference controllers (the layout of the Kalman
    # estimate, with the true values)
    "privileged": (
        *_STATE,
        ("body_acceleration", "m/s^2", 5.0),
        ("wheel_acceleration", "m/s^2", 50.0),
        *_CURRENT,
    ),
}
#: Observation modes computed from another mode's observation after the core's step:
#: (entries, the mode the core computes). "kalman": the Kalman estimate of the state from the
#: sensors (mr_suspension_env.estimation), then the measured accelerations and the current.
ESTIMATED_OBSERVATIONS: dict[str, tuple[tuple[tuple[str, str, float], ...], str]] = {
    "kalman": (
        (
            *_STATE,
            ("measured_body_acceleration", "m/s^2", 5.0),
            ("measured_wheel_acceleration", "m/s^2", 50.0),
            *_CURRENT,
        ),
        "sensors",
    ),
}
#: "kalman-wk": the "kalman" entries, then the six states of the Wk weighting run on the
#: measured body acceleration (mr_suspension_env.estimation.WkStates, in scipy's controllable
#: canonical form; state j has the unit of m/s^2 times s^j). The comfort reward weighs the
#: body acceleration by Wk, so the reward depends on the filter's memory; this mode gives an
#: agent what the shaped LQR controller feeds back. Scales: powers of ten near each state's
#: RMS at 0 A on the default road.
ESTIMATED_OBSERVATIONS["kalman-wk"] = (
    (
        *ESTIMATED_OBSERVATIONS["kalman"][0],
        *(
            (f"wk_state_{j}", f"m s^{j - 2}", scale)
            for j, scale in enumerate((1e-2, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8), start=1)
        ),
    ),
    "sensors",
)
ACTION_MODES = ("normalized", "physical")


def observation_table(mode: str) -> tuple[tuple[str, str, float], ...]:
    """The (name, unit, scale) entries of an observation mode, computed or estimated."""
    if mode in ESTIMATED_OBSERVATIONS:
        return ESTIMATED_OBSERVATIONS[mode][0]
    return OBSERVATIONS[mode]


def core_mode(mode: str) -> str:
    """The observation mode the compiled core computes for ``mode``."""
    return ESTIMATED_OBSERVATIONS[mode][1] if mode in ESTIMATED_OBSERVATIONS else mode


class RewardTerm(NamedTuple):
    """A named reward term: -weight x the mean over the control period's sub-steps of
    (quantity / reference)^2, or of quantity / reference if not ``squared``. ``quantity`` is
    a name of :data:`mr_suspension_env.core.observe.QUANTITIES`; ``reference`` a value in its
    unit or a function of the EnvConfig that gives one."""

    weight: float
    quantity: str
    reference: float | Callable[[Any], float]
    squared: bool = True


def _largest_coil_power(config: EnvConfig) -> float:
    return config.vehicle.coil_resistance * config.damper.current_range[1] ** 2


#: The reward terms by name, with their default weights. Comfort is the benchmark's headline
#: metric, the Wk-weighted body acceleration (its mean square over an episode is a_w^2); the
#: unweighted form is there with weight 0 (``reward_weights={"comfort": 0,
#: "comfort_unweighted": 1}`` swaps them). The weights rank the passive frontier as the
#: benchmark does: on the default ride every constant current's episode reward falls as the
#: current, and with it a_w, rises (experiments/reward_weights.py), while deflection and tyre
#: load still count, so that a policy with less of them at the same comfort earns more.
REWARD_TERMS: dict[str, RewardTerm] = {
    "comfort": RewardTerm(1.0, "weighted_body_acceleration", 1.0),  # 1 m/s^2
    "comfort_unweighted": RewardTerm(0.0, "body_acceleration", 1.0),  # 1 m/s^2
    "rattle": RewardTerm(0.3, "suspension_deflection", 0.02),  # 20 mm
    "road_holding": RewardTerm(0.3, "dynamic_tyre_load", 0.3),  # 30 % of the static load
    "energy": RewardTerm(0.0, "coil_power", _largest_coil_power, squared=False),  # P / P_max
}

#: The info values of every step, quantities of mr_suspension_env.core.observe; FLAGS are
#: reported as bool.
INFO_KEYS: tuple[str, ...] = (
    "body_acceleration",
    "wheel_acceleration",
    "suspension_deflection",
    "tyre_force",
    "current",
    "command",
    "damper_force",
    "out_of_domain",
    "domain_excess",
    "action_clipped",
    "time",
)
FLAGS = frozenset({"out_of_domain", "action_clipped"})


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

    @property
    def max_steps(self) -> int:
        return round(self.episode_length / self.control_period)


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
) -> EnvConfig:
    """Resolve and check the environment's keyword arguments."""
    speed = _number("speed [m/s]", speed)
    episode_length = _number("episode_length [s]", episode_length)
    control_period = _number("control_period [s]", control_period)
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
    if observation not in OBSERVATIONS and observation not in ESTIMATED_OBSERVATIONS:
        modes = sorted(OBSERVATIONS) + sorted(ESTIMATED_OBSERVATIONS)
        raise ValueError(f"unknown observation mode {observation!r}; choose one of {modes}")
    if action_mode not in ACTION_MODES:
        raise ValueError(f"unknown action_mode {action_mode!r}; choose one of {list(ACTION_MODES)}")
    weights = {name: term.weight for name, term in REWARD_TERMS.items()}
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
    resolved_damper = make_damper(damper)
    _warn_if_active(resolved_damper)
    return EnvConfig(
        damper=resolved_damper,
        road=resolved_road,
        vehicle=make_vehicle(vehicle),
        episode_length=float(episode_length),
        control_period=float(control_period),
        substeps=int(substeps),
        reward_weights=weights,
        observation=observation,
        action_mode=action_mode,
        sensors=make_sensors(sensor_noise),
    )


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
    """``value`` as a float, or TypeError naming the argument."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a number; got {value!r}")
    return float(value)


#: Coarse passivity margins [N s/m] of the ANFIS networks seen, by their packed parameters.
_MARGINS: dict[bytes, float] = {}


def _warn_if_active(damper: DamperModel) -> None:
    """Warn when an ANFIS damper can inject energy (a negative passivity margin on a coarse
    grid of its training ring: 73 angles, 5 radii, 9 currents, 40 ms; ``fit-anfis`` checks a
    finer one). Checked once per network a process sees, not once per environment."""
    from mr_suspension_env.dampers import AnfisDamper
    from mr_suspension_env.dampers.forms import compiled_form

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
    size = len(observation_table(config.observation))
    observation = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
    lo, hi = config.damper.current_range
    if config.action_mode == "normalized":
        action = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    else:
        action = spaces.Box(lo, hi, shape=(1,), dtype=np.float32)
    return observation, action


class OutputTables(NamedTuple):
    """The tables of one configuration as the core packs them (see core.params.pack)."""

    observation: tuple[tuple[str, float], ...]  # (quantity, scale)
    terms: tuple[tuple[str, float, float, bool], ...]  # (quantity, weight, reference, squared)
    info: tuple[str, ...]


class OutputLayout:
    """The columns of the core's output row for one configuration: the observation, the
    reward, its terms, then the info values, in the order of the tables."""

    def __init__(self, config: EnvConfig) -> None:
        table = OBSERVATIONS[core_mode(config.observation)]
        self.observation_names = tuple(name for name, _, _ in table)
        self.term_names = tuple(REWARD_TERMS)
        self.info_names = INFO_KEYS
        n_obs, n_terms = len(self.observation_names), len(self.term_names)
        self.observation = slice(0, n_obs)
        self.reward = n_obs
        self.terms = slice(n_obs + 1, n_obs + 1 + n_terms)
        self.info = slice(self.terms.stop, self.terms.stop + len(INFO_KEYS))
        self.size = self.info.stop
        self.flags = tuple(name in FLAGS for name in INFO_KEYS)
        self.flag_names = tuple(name for name in INFO_KEYS if name in FLAGS)
        terms = []
        for name, term in REWARD_TERMS.items():
            reference = term.reference(config) if callable(term.reference) else term.reference
            terms.append((term.quantity, config.reward_weights[name], reference, term.squared))
        self.tables = OutputTables(
            tuple((name, scale) for name, _, scale in table),
            tuple(terms),
            INFO_KEYS,
        )

    def info_dict(self, row: list[float]) -> dict[str, Any]:
        """The info of one car from its output row (as a list)."""
        info: dict[str, Any] = dict(zip(self.info_names, row[self.info]))  # noqa: B905
        for name in self.flag_names:
            info[name] = info[name] != 0.0
        info["reward_terms"] = dict(zip(self.term_names, row[self.terms]))  # noqa: B905
        return info
