"""Drive policies over a set of road seeds in the native vector environment.

One car per seed, all stepped together; each policy predicts on its whole batch at every
step. Policies run on the same seeds see the same road realisations and sensor noise, which
is what makes their comparison paired (:mod:`mr_suspension_env.benchmark` runs it so).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mr_suspension_env.controllers.base import Controller
from mr_suspension_env.envs import VECTOR_ENVS
from mr_suspension_env.envs.body_spec import BODY_FIGURES
from mr_suspension_env.metrics import FIGURES

#: The environment arguments a policy may have of its own (:attr:`Policy.env_kwargs`).
OWN_ENV_KWARGS = ("preview",)


@dataclass(frozen=True)
class Policy:
    """A named policy: ``make(env)`` builds it for an environment with ``observation``;
    ``kind`` is ``passive``, ``controller``, ``reference`` (reads privileged state) or
    ``agent``. ``env_kwargs`` are environment arguments of this policy's own over the run's
    (a sensor it alone has, such as the exact road ahead of ``nmpc-preview [privileged]``):
    nothing that changes the road or the car."""

    name: str
    make: Callable[[Any], Any]
    observation: str | None = "kalman"
    kind: str = "controller"
    parameters: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        changing = sorted(set(self.env_kwargs) - set(OWN_ENV_KWARGS))
        if changing:
            raise ValueError(
                f"policy {self.name!r}: its own environment arguments may be "
                f"{list(OWN_ENV_KWARGS)} (a sensor of its own), not {changing}: those would "
                "change the road or the car the comparison pairs"
            )

    @property
    def setting(self) -> tuple[str | None, str]:
        """What the policy's environment is built with beyond the run's: policies of one
        setting share a vector environment."""
        return self.observation, repr(sorted(self.env_kwargs.items()))


def run_policies(
    policies: Sequence[Policy],
    seeds: Sequence[int],
    record: bool = False,
    progress: Callable[[int], None] = lambda car_steps: None,
    car: str = "quarter",
    extra: Sequence[str] = (),
    **env_kwargs: Any,
) -> tuple[dict[str, dict[str, np.ndarray]], np.ndarray, dict[str, np.ndarray]]:
    """Drive each policy on one car per seed to the end of the episode; policies that share an
    observation mode and their own environment arguments (:attr:`Policy.setting`) share one
    vector environment (car k * len(seeds) + i is policy k on seed i); every policy drives the
    same roads. Returns the episode metrics {policy:
    {metric: (seeds,)}} and, if ``record``, the times [s] and each policy's body acceleration
    {policy: (steps, seeds)} (the seat's on the half and full car). ``progress(car_steps)`` is
    called after every step; a policy's observation None is the environment's default mode.
    ``car`` is the vehicle (:data:`VECTOR_ENVS`); the half and full car's metrics add
    :data:`BODY_FIGURES`; ``extra`` names more episode metrics to keep (the body cars'
    ``deflection_rms_corners``: (seeds, corners))."""
    n = len(seeds)
    metrics: dict[str, dict[str, np.ndarray]] = {}
    series: dict[str, np.ndarray] = {}
    times = np.empty(0)
    for setting in dict.fromkeys(p.setting for p in policies):
        group = [p for p in policies if p.setting == setting]
        mode = group[0].observation
        observation = {} if mode is None else {"observation": mode}
        env = VECTOR_ENVS[car](n * len(group), **observation, **(env_kwargs | group[0].env_kwargs))
        built = [p.make(env) for p in group]
        for policy in built:
            getattr(policy, "reset", lambda: None)()
        obs, _ = env.reset(seed=[int(s) for s in seeds] * len(group))
        history, clock = [], []
        while True:
            action = np.concatenate(
                [_predict(policy, obs[k * n : (k + 1) * n]) for k, policy in enumerate(built)]
            )
            obs, _, _, truncated, info = env.step(action)
            progress(env.num_envs)
            if record:
                history.append(
                    info["body_acceleration" if car == "quarter" else "seat_acceleration"]
                )
                clock.append(info["time"][0])
            if truncated.all():
                break
        env.close()
        times = np.array(clock)
        for k, policy in enumerate(group):
            cars = slice(k * n, (k + 1) * n)
            episode = info["episode_metrics"]
            figures = (*FIGURES, *(() if car == "quarter" else BODY_FIGURES), *extra)
            metrics[policy.name] = {m: np.asarray(episode[m], dtype=float)[cars] for m in figures}
            if record:
                series[policy.name] = np.array(history)[:, cars]
    return metrics, times, series


def _predict(policy: Any, obs: np.ndarray) -> np.ndarray:
    action, _ = policy.predict(obs, deterministic=True)
    return np.asarray(action, dtype=np.float32).reshape(len(obs), -1)


def rollout(
    make: Callable[[Any], Controller], seeds: Sequence[int], **env_kwargs: Any
) -> dict[str, np.ndarray]:
    """Episode metrics (arrays over ``seeds``) of the controller ``make(env)`` driving one car
    per road seed of an ``MRQuarterCarVectorEnv(**env_kwargs)``."""
    policy = Policy("policy", make, observation=env_kwargs.pop("observation", None))
    return run_policies([policy], seeds, **env_kwargs)[0]["policy"]
