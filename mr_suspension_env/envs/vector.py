"""The native vector environment: N quarter cars stepped together as arrays.

``gym.make_vec("MRQuarterCar-v0", num_envs=N, vectorization_mode="vector_entry_point")``.
Results equal N single environments seeded ``seed, seed + 1, ...`` (tested).
Episodes end together only if they start together; each car autoresets on the step after its episode
ended (Gymnasium's next-step autoreset: that step returns the reset observation with reward 0
and ignores the action).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from mr_suspension_env.dampers.base import FloatArray
from mr_suspension_env.envs import randomisation
from mr_suspension_env.envs.batch import QuarterCarBatch
from mr_suspension_env.envs.spec import check_action, config_of, single_spaces


class MRQuarterCarVectorEnv(VectorEnv):
    """``num_envs`` quarter cars with the arguments of :class:`MRQuarterCarEnv`."""

    metadata: ClassVar[dict[str, Any]] = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer; got {num_envs}")
        kwargs.pop("render_mode", None)
        self.num_envs = int(num_envs)
        self._build(kwargs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] = []
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._failed = False

    def _build(self, kwargs: dict[str, Any]) -> None:
        """The configuration, the single car's spaces and the batch of the cars (a vehicle's
        vector environment overrides it)."""
        self.config = config_of(kwargs)
        self.single_observation_space, self.single_action_space = single_spaces(self.config)
        self.batch = QuarterCarBatch(self.config, self.num_envs)

    def _outputs(self, out: FloatArray) -> tuple[FloatArray, dict[str, Any]]:
        """The rewards and the info of a step from the batch's output rows."""
        layout = self.batch.layout
        info_values = out[:, layout.info]
        infos: dict[str, Any] = {
            name: info_values[:, k] != 0.0 if flag else info_values[:, k].copy()
            for k, (name, flag) in enumerate(zip(layout.info_names, layout.flags, strict=True))
        }
        infos["reward_terms"] = {
            name: out[:, layout.terms][:, k].copy() for k, name in enumerate(layout.term_names)
        }
        return out[:, layout.reward].copy(), infos

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        if seed is None or isinstance(seed, int):
            seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"need {self.num_envs} seeds; got {len(seeds)}")
        if seed is not None or not self._rngs:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._failed = False
        observations = self.reset_cars(np.arange(self.num_envs))
        infos: dict[str, Any] = {}
        if getattr(self.config, "randomise", None) is not None:  # each car's draws, by value
            for i, values in enumerate(self.batch.drawn):
                infos = self._add_info(infos, randomisation.info(values), i)
        return observations, infos

    def reset_cars(self, cars: Any) -> FloatArray:
        """Start a new episode for the cars ``cars`` (indices) now, each continuing its own
        random stream, and return their observations: what ``reset`` and the next-step
        autoreset do, and what adapters with same-step autoreset call (such as
        :class:`mr_suspension_env.agents.vec_env.NativeVecEnv`)."""
        cars = np.asarray(cars, dtype=np.int64).reshape(-1)
        if cars.size and (cars.min() < 0 or cars.max() >= self.num_envs):
            raise ValueError(f"car indices must lie in [0, {self.num_envs}); got {cars}")
        if not self._rngs:
            raise RuntimeError("call reset() before reset_cars()")
        self.batch.reset(cars, [self._rngs[i] for i in cars])
        self._steps[cars] = 0
        self._autoreset[cars] = False
        return self.batch.observation_at_rest(cars)

    def episode_metrics(self, car: int) -> dict[str, Any]:
        """Car ``car``'s episode metrics so far (see MRQuarterCarEnv.episode_metrics)."""
        return self.batch.episode_metrics(car)

    def step(
        self, actions: Any
    ) -> tuple[FloatArray, FloatArray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._rngs or self._failed:
            raise RuntimeError("call reset() before step() (and after a failed step)")
        shape = (self.num_envs, *self.single_action_space.shape)
        try:
            out = self.batch.step(check_action(actions, (shape,)))
        except FloatingPointError:
            self._failed = True  # the cars' times have moved on, their step counts not: reset
            raise
        restart = self._autoreset.copy()
        self._steps += 1
        observations = self.batch.observations()
        reward, infos = self._outputs(out)
        truncated = self._steps >= self.config.max_steps
        for i in np.flatnonzero(truncated & ~restart):
            infos = self._add_info(infos, {"episode_metrics": self.batch.episode_metrics(i)}, i)
        # Next-step autoreset: cars whose episode ended on the previous step start again now.
        if restart.any():
            again = np.flatnonzero(restart)
            observations[again] = self.reset_cars(again)
            reward[again] = 0.0
        truncated &= ~restart
        self._autoreset = truncated.copy()
        terminated = np.zeros(self.num_envs, dtype=bool)
        return observations, reward, terminated, truncated, infos
