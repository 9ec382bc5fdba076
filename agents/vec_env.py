"""The native vector environment presented to Stable-Baselines3 as a ``VecEnv``.

``DummyVecEnv`` of N single environments steps N Python environments one after another;
:class:`NativeVecEnv` steps the N cars of one :class:`MRQuarterCarVectorEnv` as arrays in the
compiled core. Transitions are the same (tested against ``DummyVecEnv`` on the same seeds):
car i of ``NativeVecEnv`` seeded s is the single environment seeded s + i, as SB3's
``VecEnv.seed`` numbers them. Episodes follow SB3's convention, not Gymnasium's: a car whose
episode ends is reset in the same step, its last observation is in
``info["terminal_observation"]``, ``info["TimeLimit.truncated"]`` says it was truncated, and
``info["episode_metrics"]`` holds the episode's metrics (as the Gymnasium environments give
them).

``fixed_seeds`` makes every reset start the same roads (for evaluation on held-out seeds: each
evaluation sees the same episodes, so its learning curve is not road noise).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvObs, VecEnvStepReturn

from mr_suspension_env.envs import VECTOR_ENVS
from mr_suspension_env.envs.vector import MRQuarterCarVectorEnv


class NativeVecEnv(VecEnv):
    """``num_envs`` cars of ``MRQuarterCarVectorEnv(num_envs, **env_kwargs)`` (or the vector
    environment ``env``) as a Stable-Baselines3 ``VecEnv``; ``car="half"`` or ``"full"`` among
    the keyword arguments makes the half or full car's (:data:`mr_suspension_env.envs.
    VECTOR_ENVS`)."""

    def __init__(
        self,
        num_envs: int | None = None,
        env: MRQuarterCarVectorEnv | None = None,
        fixed_seeds: Sequence[int] | None = None,
        **env_kwargs: Any,
    ) -> None:
        if env is None:
            if num_envs is None:
                raise TypeError("give num_envs (and the environment's keyword arguments) or env")
            kwargs = dict(env_kwargs)
            car = kwargs.pop("car", "quarter")
            if car not in VECTOR_ENVS:
                raise ValueError(f"unknown car {car!r}; choose one of {list(VECTOR_ENVS)}")
            env = VECTOR_ENVS[car](num_envs, **kwargs)
        elif env_kwargs or (num_envs is not None and num_envs != env.num_envs):
            raise TypeError("give either env or num_envs with keyword arguments, not both")
        self.env = env
        if fixed_seeds is not None and len(fixed_seeds) != env.num_envs:
            raise ValueError(f"need {env.num_envs} fixed seeds; got {len(fixed_seeds)}")
        self.fixed_seeds = None if fixed_seeds is None else [int(s) for s in fixed_seeds]
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None

    @property
    def config(self):
        return self.env.config

    def reset(self) -> VecEnvObs:
        seeds = self.fixed_seeds
        if seeds is None and self._seeds[0] is not None:  # VecEnv.seed(s): car i gets s + i
            seeds = [int(s) for s in self._seeds]
        obs, _ = self.env.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

    def step_wait(self) -> VecEnvStepReturn:
        obs, reward, terminated, truncated, info = self.env.step(self._actions)
        done = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        ended = np.flatnonzero(done)
        if ended.size:
            metrics = info.get("episode_metrics", {})
            for i in ended:
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                infos[i]["episode_metrics"] = {key: values[i] for key, values in metrics.items()}
            if self.fixed_seeds is not None and ended.size == self.num_envs:
                obs = self.reset()
            else:
                obs[ended] = self.env.reset_cars(ended)
        return obs, reward.astype(np.float32), done, infos

    def close(self) -> None:
        self.env.close()

    # VecEnv's attribute and method access: one underlying environment for all cars
    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.env, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list:
        result = getattr(self.env, method_name)(*args, **kwargs)
        return [result] * len(self._get_indices(indices))

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._get_indices(indices))

    def _get_indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
