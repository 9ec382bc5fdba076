"""Rollout collection with Stable-Baselines3: the native vector environment against
``DummyVecEnv`` of single environments.

    python -m speed.collection [--cars 16 64] [--timesteps 65536] [--repeats 3] [--record]

PPO (the hyper-parameters of agents/hyperparams/ppo.yml, one torch thread as ``mr-suspension
train`` runs it) with N cars (16 and 64), once through
:class:`mr_suspension_env.agents.vec_env.NativeVecEnv` and once through ``DummyVecEnv`` of N
``gym.make("MRQuarterCar-v0")``, both under ``VecMonitor`` and ``VecNormalize`` as
``mr-suspension train`` uses them, alternating. Prints and writes (``speed/results/
latest/collection.json``, or with ``--record`` the tracked ``speed/results/
collection.json``) the rollout collection rate (environment steps per second of the time
between a rollout's start and end, policy forward passes included), the whole training's
steps per second, and the time of one environment step alone (all cars, random actions),
which shows what part of a collection step is Stable-Baselines3's own.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import mr_suspension_env  # noqa: F401
from mr_suspension_env.agents.config import load_hyperparams, read_schedules
from mr_suspension_env.agents.vec_env import NativeVecEnv


class CollectionTimer(BaseCallback):
    """Wall time spent collecting rollouts."""

    def __init__(self) -> None:
        super().__init__()
        self.collecting = 0.0
        self._start = 0.0

    def _on_rollout_start(self) -> None:
        self._start = time.perf_counter()

    def _on_rollout_end(self) -> None:
        self.collecting += time.perf_counter() - self._start

    def _on_step(self) -> bool:
        return True


def _vec_env(kind: str, cars: int):
    if kind == "native":
        env = NativeVecEnv(cars)
    else:
        env = DummyVecEnv([lambda: gym.make("MRQuarterCar-v0") for _ in range(cars)])
    env.seed(0)
    return env


def env_step_ms(kind: str, cars: int, steps: int = 2000) -> float:
    """One step of the vector environment alone [ms], random actions."""
    env = _vec_env(kind, cars)
    env.reset()
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, cars, 1)).astype(np.float32)
    start = time.perf_counter()
    for action in actions:
        env.step(action)
    return (time.perf_counter() - start) / steps * 1e3


def measure(kind: str, cars: int, timesteps: int) -> dict[str, float]:
    params = load_hyperparams("ppo")
    for key in ("n_envs", "n_timesteps", "policy", "normalize"):
        params.pop(key)
    env = VecNormalize(VecMonitor(_vec_env(kind, cars)), gamma=0.99)
    model = PPO("MlpPolicy", env, seed=0, device="cpu", **read_schedules(params))
    timer = CollectionTimer()
    start = time.perf_counter()
    model.learn(timesteps, callback=timer)
    total = time.perf_counter() - start
    return {"collection_steps_per_s": model.num_timesteps / timer.collecting,
            "training_steps_per_s": model.num_timesteps / total,
            "env_step_ms": env_step_ms(kind, cars)}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cars", type=int, nargs="+", default=[16, 64])
    parser.add_argument("--timesteps", type=int, default=65_536)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--record", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)  # as mr-suspension train
    measure("native", 16, 8192)  # warm: kernels loaded
    result: dict[str, dict] = {}
    for cars in args.cars:
        runs: dict[str, list[dict[str, float]]] = {"native": [], "dummy": []}
        for _ in range(args.repeats):
            for kind in runs:
                runs[kind].append(measure(kind, cars, args.timesteps))
        row = {
            kind: {key: statistics.median(v[key] for v in values) for key in values[0]}
            for kind, values in runs.items()
        }
        for key in ("collection", "training"):
            rates = [row[kind][f"{key}_steps_per_s"] for kind in ("native", "dummy")]
            row[f"{key}_ratio"] = rates[0] / rates[1]
        result[f"{cars} cars"] = row
        for kind in ("native", "dummy"):
            r = row[kind]
            print(f"{cars:3d} cars {kind:>6}: collection {r['collection_steps_per_s']:6.0f} "
                  f"steps/s, training {r['training_steps_per_s']:5.0f} steps/s, "
                  f"environment step alone {r['env_step_ms']:.2f} ms")  # fmt: skip
        floor = " (floor 2)" if cars == 16 else ""
        print(f"{cars:3d} cars: collection ratio {row['collection_ratio']:.2f}{floor}, "
              f"training ratio {row['training_ratio']:.2f}")  # fmt: skip
    result["settings"] = {"timesteps": args.timesteps, "repeats": args.repeats, "torch_threads": 1}
    folder = Path(__file__).with_name("results") / ("" if args.record else "latest")
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "collection.json").write_text(json.dumps(result, indent=1))
    print(f"wrote {folder / 'collection.json'}")


if __name__ == "__main__":
    main()
