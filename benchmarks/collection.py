"""Rollout collection with Stable-Baselines3: the native vector environment against
``DummyVecEnv`` of single environments.

    python -m benchmarks.collection [--timesteps 65536] [--repeats 3] [--record]

PPO (MlpPolicy 64x64, n_steps 256, batch 512, 10 epochs: agents/hyperparams/ppo.yml) with 16
cars, once through :class:`agents.vec_env.NativeVecEnv` and once through ``DummyVecEnv`` of 16
``gym.make("MRQuarterCar-v0")``, both under ``VecMonitor`` and ``VecNormalize`` as
``mr-suspension train`` uses them, alternating. Prints and writes (``benchmarks/results/
latest/collection.json``, or with ``--record`` the tracked ``benchmarks/results/
collection.json``) the rollout collection rate (environment steps per second of the time
between a rollout's start and end, policy forward passes included) and the whole training's
steps per second. The issue's floor: the collection rate through NativeVecEnv at least twice
DummyVecEnv's.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import gymnasium as gym
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

import mr_suspension_env  # noqa: F401
from agents.train import load_hyperparams
from agents.vec_env import NativeVecEnv

CARS = 16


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


def _env(kind: str):
    if kind == "native":
        env = NativeVecEnv(CARS)
    else:
        env = DummyVecEnv([lambda: gym.make("MRQuarterCar-v0") for _ in range(CARS)])
    env.seed(0)
    return VecNormalize(VecMonitor(env), gamma=0.99)


def measure(kind: str, timesteps: int) -> dict[str, float]:
    params = load_hyperparams("ppo")
    for key in ("n_envs", "n_timesteps", "policy", "normalize"):
        params.pop(key)
    model = PPO("MlpPolicy", _env(kind), seed=0, device="cpu", **params)
    timer = CollectionTimer()
    start = time.perf_counter()
    model.learn(timesteps, callback=timer)
    total = time.perf_counter() - start
    return {"collection_steps_per_s": model.num_timesteps / timer.collecting,
            "training_steps_per_s": model.num_timesteps / total}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--timesteps", type=int, default=65_536)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--record", action="store_true")
    args = parser.parse_args()
    measure("native", 4096)  # warm: kernels loaded, torch threads started
    runs: dict[str, list[dict[str, float]]] = {"native": [], "dummy": []}
    for _ in range(args.repeats):
        for kind in runs:
            runs[kind].append(measure(kind, args.timesteps))
    result = {}
    for kind, values in runs.items():
        result[kind] = {key: statistics.median(v[key] for v in values) for key in values[0]}
    ratio = (result["native"]["collection_steps_per_s"]
             / result["dummy"]["collection_steps_per_s"])  # fmt: skip
    result["collection_ratio"] = ratio
    result["training_ratio"] = (result["native"]["training_steps_per_s"]
                                / result["dummy"]["training_steps_per_s"])  # fmt: skip
    result["settings"] = {"cars": CARS, "timesteps": args.timesteps, "repeats": args.repeats}
    for kind in ("native", "dummy"):
        r = result[kind]
        print(f"{kind:>6}: collection {r['collection_steps_per_s']:8.0f} steps/s, "
              f"training {r['training_steps_per_s']:7.0f} steps/s")  # fmt: skip
    print(f"collection ratio {ratio:.2f} (floor 2), training ratio {result['training_ratio']:.2f}")
    folder = Path(__file__).with_name("results") / ("" if args.record else "latest")
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "collection.json").write_text(json.dumps(result, indent=1))
    print(f"wrote {folder / 'collection.json'}")


if __name__ == "__main__":
    main()
