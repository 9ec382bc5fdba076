"""What every controller shares: the Stable-Baselines3 ``predict`` interface, named readings
of the observation, and the damper's axis.

A controller is built for one environment (single or vector, wrapped or not): it reads the
environment's configuration (vehicle, damper, observation mode, action mode) and from then on
sees only observations, never the simulator's state. It declares the quantities it needs;
:meth:`Controller.predict` turns each observation row back into physical values through the
observation mode's table (``mr_suspension_env.engine.outputs.OBSERVATIONS``), computes the coil
current in numpy for the whole batch at once, and returns the action in the environment's
action mode.

Sign conventions are the package's: positions and velocities up, deflection d = z_s - z_u
(> 0 extension), damper force F > 0 resisting extension, acting on the body as -r F and on
the wheel as +r F with r the motion ratio. The damper's own displacement and velocity are
r d and r (v_s - v_u).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.engine.inverse import current_for_force
from mr_suspension_env.envs.spec import (
    ESTIMATED_OBSERVATIONS,
    OBSERVATIONS,
    EnvConfig,
    observation_table,
)


def _same(value: FloatArray) -> FloatArray:
    return value


#: Where a controller reads a quantity that its observation mode does not carry itself, in
#: order of preference: (the entries it is computed from, how). The suspension velocity from
#: the two velocities or else the height sensor's rate; the rest from what its sensor reads
#: (the "sensors" and "kalman" modes).
ALTERNATIVES: dict[str, tuple[tuple[tuple[str, ...], Callable[..., FloatArray]], ...]] = {
    "suspension_velocity": (
        (("body_velocity", "wheel_velocity"), lambda v_s, v_u: v_s - v_u),
        (("measured_deflection_rate",), _same),
    ),
    "body_acceleration": ((("measured_body_acceleration",), _same),),
    "wheel_acceleration": ((("measured_wheel_acceleration",), _same),),
    "suspension_deflection": ((("measured_deflection",), _same),),
}


def _source(
    names: tuple[str, ...], quantity: str
) -> tuple[tuple[str, ...], Callable[..., FloatArray]] | None:
    """The observation entries ``quantity`` is read from and how, or None if the mode lacks
    them."""
    if quantity in names:
        return (quantity,), _same
    for parts, combine in ALTERNATIVES.get(quantity, ()):
        if all(part in names for part in parts):
            return parts, combine
    return None


def _available(names: tuple[str, ...], quantity: str) -> bool:
    return _source(names, quantity) is not None


def _has_all(mode: str, quantities: tuple[str, ...]) -> bool:
    names = tuple(name for name, _, _ in observation_table(mode))
    return all(_available(names, q) for q in quantities)


def env_config(env: Any) -> EnvConfig:
    """The EnvConfig of a (possibly wrapped) single or vector MR quarter-car environment, or
    the EnvConfig itself."""
    if isinstance(env, EnvConfig):
        return env
    inner = getattr(env, "unwrapped", env)
    config = getattr(inner, "config", None)
    if not isinstance(config, EnvConfig):
        body = " (on the half and full car: PerCorner(env, law), BodyLQR, BodyMPC)"
        raise TypeError(
            "a controller is built for an MR quarter-car environment (gym.make or "
            f"gym.make_vec of 'MRQuarterCar-v0', or an EnvConfig); got "
            f"{type(inner).__name__}{body if hasattr(config, 'corners') else ''}"
        )
    return config


def episode_starts(episode_start: Any, cars: int) -> np.ndarray:
    """``predict``'s ``episode_start`` as booleans (cars,), or a ValueError if it does not
    have one entry per car."""
    starts = np.asarray(episode_start, dtype=bool).reshape(-1)
    if starts.size != cars:
        raise ValueError(f"episode_start needs one entry per observation ({cars}); got shape "
                         f"{np.shape(episode_start)}")  # fmt: skip
    return starts


def as_action(current: FloatArray, current_range: tuple[float, float], mode: str) -> np.ndarray:
    """Coil currents [A], clipped to ``current_range``, as float32 actions of the action
    ``mode`` ("normalized": -1 at the least current, +1 at the largest; "physical": A)."""
    lo, hi = current_range
    current = np.clip(current, lo, hi)
    if mode == "normalized":
        current = 2.0 * (current - lo) / (hi - lo) - 1.0
    return current.astype(np.float32)


class Readings(Mapping[str, FloatArray]):
    """Physical values [SI] of a batch of observations, by quantity name."""

    def __init__(self, obs: FloatArray, names: tuple[str, ...], scales: FloatArray) -> None:
        self._values = dict(zip(names, (obs * scales).T, strict=True))

    def __getitem__(self, name: str) -> FloatArray:
        if name in self._values:
            return self._values[name]
        source = _source(tuple(self._values), name)
        if source is None:
            raise KeyError(name)
        parts, combine = source
        return combine(*(self._values[part] for part in parts))

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)


class Controller:
    """Base class: subclasses set :attr:`needs` and implement :meth:`current`."""

    #: Quantities (names of mr_suspension_env.engine.observe.QUANTITIES) the law reads.
    needs: ClassVar[tuple[str, ...]] = ()

    def __init__(self, env: Any) -> None:
        self.config = config = env_config(env)
        table = observation_table(config.observation, config.preview)
        self.names = tuple(name for name, _, _ in table)
        self.scales = np.array([scale for _, _, scale in table])
        missing = [q for q in self.needs if not _available(self.names, q)]
        if missing:
            every = (*OBSERVATIONS, *ESTIMATED_OBSERVATIONS)
            modes = [mode for mode in every if _has_all(mode, self.needs)]
            raise ValueError(
                f"{type(self).__name__} needs {list(self.needs)}, but observation "
                f"{config.observation!r} lacks {missing}; the observation modes that have them: "
                f"{modes or 'none yet'}"
            )
        self.vehicle = config.vehicle
        self.damper = config.damper
        self.ratio = config.vehicle.motion_ratio
        self.lo, self.hi = config.damper.current_range

    def reset(self) -> None:
        """Forget any internal state (a new episode for every car)."""

    def current(self, x: Readings) -> FloatArray:
        """The coil current command [A] for each car, shape (n,)."""
        raise NotImplementedError

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions for one observation (k,) -> (1,) or a batch (n, k) -> (n, 1), in the
        environment's action mode; ``state`` is returned unchanged, ``episode_start`` (n,)
        resets the internal state of the cars where it is true."""
        obs = np.asarray(observation, dtype=float)
        single = obs.ndim == 1
        obs = obs[None] if single else obs
        if obs.ndim != 2 or obs.shape[1] != len(self.names):
            raise ValueError(
                f"{type(self).__name__} expects observations of shape ({len(self.names)},) or "
                f"(n, {len(self.names)}) for observation {self.config.observation!r}; got "
                f"{np.shape(observation)}"
            )
        if not np.all(np.isfinite(obs)):
            raise ValueError("observations must be finite")
        if episode_start is not None:
            self._restart(episode_starts(episode_start, obs.shape[0]))
        current = self.current(Readings(obs, self.names, self.scales))
        action = as_action(current, self.damper.current_range, self.config.action_mode)
        action = action.reshape(-1, 1)
        return (action[0] if single else action), state

    def _restart(self, cars: np.ndarray) -> None:
        """Reset the internal state of the cars where ``cars`` is true (stateless: nothing)."""

    # ---------------------------------------------------------------- helpers for the laws
    def damper_motion(self, x: Readings) -> tuple[FloatArray, FloatArray]:
        """The damper's displacement [m] and velocity [m/s] from deflection and its rate."""
        return self.ratio * x["suspension_deflection"], self.ratio * x["suspension_velocity"]

    def current_for(self, force: FloatArray, x: Readings) -> FloatArray:
        """The current [A] for a desired damper force [N] (damper axis) through the inverse
        model; where the force would not resist the damper's motion (a semi-active damper
        cannot push), the least current."""
        d, v = self.damper_motion(x)
        passive = force * v > 0
        out = np.full(force.shape, self.lo)
        if passive.any():
            out[passive] = current_for_force(self.damper, force[passive], d[passive], v[passive])
        return out

    def on_off(self, switch_on: np.ndarray, on_current: float | None = None) -> FloatArray:
        """``on_current`` [A] (default: the largest) where ``switch_on``, the least elsewhere."""
        return np.where(switch_on, self.hi if on_current is None else on_current, self.lo)

    def _current_level(self, name: str, value: float) -> float:
        if not (math.isfinite(value) and self.lo <= value <= self.hi):
            raise ValueError(f"{name} must lie in [{self.lo}, {self.hi}] A; got {value}")
        return float(value)

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.parameters().items())
        return f"{type(self).__name__}({params})"

    def parameters(self) -> dict[str, Any]:
        """The controller's tunable parameters (for tables and repr)."""
        return {}
