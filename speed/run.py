"""Performance benchmarks: figures and ratios against peers, measured in one run.

    python -m speed.run [--quick] [--record]

Writes ``speed/results/latest/run.json`` (not tracked), or with ``--record`` the
tracked ``speed/results/run.json``, and prints the headline figures beside the recorded
ones.

1. Single environment through ``gym.make`` (default wrappers), random actions, against
   Gymnasium's ``CartPole-v1`` through ``gym.make``: steps per second, alternating runs.
2. Native vector environment: simulated car-seconds per wall-clock second at N = 64 ... 16384
   (the cost curve) and the peak resident memory at the largest N.
3. Stable-Baselines3 PPO (MlpPolicy, n_steps 2048, 1 env) on the environment against PPO on
   ``Pendulum-v1`` with the same settings: env steps per second, and the environment's share
   of training wall time (time inside ``env.step``).
4. Start-up: ``import mr_suspension_env`` plus the first ``reset`` and ``step``, in a fresh
   interpreter.

Each figure is the median of the repetitions; the spread (min-max) is printed beside it.
Floors: (1) ratio >= 0.8; (2) >= 4000 car-s/s at N = 4096; (3) env share < 5 %; (4) < 2 s
warm. Run it twice after editing the core: the first run compiles inside the benchmark.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import mr_suspension_env  # noqa: F401


def spread(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def steps_per_second(env_id: str, steps: int, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.step(actions[0])  # warm (our first step loads the cached kernel); same for both envs
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def single_env(repeats: int, steps: int) -> dict:
    ours, cartpole = [], []
    for _ in range(repeats):  # alternate the two
        ours.append(steps_per_second("MRQuarterCar-v0", steps))
        cartpole.append(steps_per_second("CartPole-v1", steps))
    ratios = [a / b for a, b in zip(ours, cartpole, strict=True)]
    return {
        "MRQuarterCar-v0 steps/s": spread(ours),
        "CartPole-v1 steps/s": spread(cartpole),
        "ratio": spread(ratios),
    }


def vector_env(sizes: list[int], steps: int, repeats: int) -> dict:
    curve = {}
    for n in sizes:
        rates = []
        for _ in range(repeats):
            envs = gym.make_vec(
                "MRQuarterCar-v0", num_envs=n, vectorization_mode="vector_entry_point"
            )
            envs.reset(seed=0)
            actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 1)).astype(np.float32)
            envs.step(actions[0])  # warm: the first call loads the cached parallel kernel
            start = time.perf_counter()
            for a in actions:
                envs.step(a)
            rates.append(n * steps * 0.01 / (time.perf_counter() - start))
        curve[n] = spread(rates)
    base = curve[sizes[0]]["median"]  # wall time per car-second is 1 / rate
    return {
        "car-seconds per second": curve,
        "cost per car relative to the smallest N": {n: base / curve[n]["median"] for n in sizes},
        "peak RSS after the largest N [MB]": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        / 1024,
    }


class TimedEnv(gym.Wrapper):
    """Accumulates the wall time spent inside step() and reset()."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.seconds = 0.0

    def step(self, action):
        start = time.perf_counter()
        out = self.env.step(action)
        self.seconds += time.perf_counter() - start
        return out

    def reset(self, **kwargs):
        start = time.perf_counter()
        out = self.env.reset(**kwargs)
        self.seconds += time.perf_counter() - start
        return out


def ppo(timesteps: int, repeats: int) -> dict:
    from stable_baselines3 import PPO

    results: dict[str, dict[str, list[float]]] = {}
    for _ in range(repeats):
        for env_id in ("MRQuarterCar-v0", "Pendulum-v1"):
            env = TimedEnv(gym.make(env_id))
            model = PPO("MlpPolicy", env, n_steps=2048, seed=0, device="cpu", verbose=0)
            start = time.perf_counter()
            model.learn(total_timesteps=timesteps)
            wall = time.perf_counter() - start
            entry = results.setdefault(env_id, {"steps/s": [], "env share": []})
            entry["steps/s"].append(timesteps / wall)
            entry["env share"].append(env.seconds / wall)
    out = {env_id: {k: spread(v) for k, v in r.items()} for env_id, r in results.items()}
    out["steps/s ratio (ours / Pendulum)"] = spread(
        [
            a / b
            for a, b in zip(
                results["MRQuarterCar-v0"]["steps/s"],
                results["Pendulum-v1"]["steps/s"],
                strict=True,
            )
        ]
    )
    return out


def startup(repeats: int) -> dict:
    code = (
        "import time; t = time.perf_counter(); import gymnasium as gym, mr_suspension_env; "
        "env = gym.make('MRQuarterCar-v0'); env.reset(seed=0); "
        "env.step(env.action_space.sample()); "
        "print(time.perf_counter() - t)"
    )
    times = [
        float(
            subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, check=True
            ).stdout
        )
        for _ in range(repeats)
    ]
    return {"import + first reset + step [s]": spread(times)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    parser.add_argument(
        "--record",
        action="store_true",
        help="write the figures to speed/results/run.json (tracked) instead of "
        "speed/results/latest/run.json (ignored by git)",
    )
    args = parser.parse_args()
    results = Path(__file__).parent / "results"
    target = results / "run.json" if args.record else results / "latest" / "run.json"
    recorded = results / "run.json"
    before = json.loads(recorded.read_text()) if recorded.exists() else None
    quick = args.quick
    report = {
        "machine": f"{platform.machine()}, Python {platform.python_version()}",
        "single env": single_env(repeats=3 if quick else 5, steps=500 if quick else 20000),
        "vector env": vector_env(
            [64, 256] if quick else [64, 256, 1024, 4096, 16384],
            steps=20 if quick else 100,
            repeats=1 if quick else 3,
        ),
        "ppo": ppo(timesteps=2048 if quick else 8192, repeats=1 if quick else 3),
        "startup": startup(repeats=2 if quick else 5),
    }
    print(json.dumps(report, indent=1))
    if before is not None:
        print("against the recorded run (speed/results/run.json):")
        for name, get in HEADLINES.items():
            print(f"  {name}: {get(report):.3g} now, {get(before):.3g} recorded")
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {target}")


#: The figures the floors are about, from a report.
HEADLINES = {
    "single env / CartPole-v1 (median)": lambda r: r["single env"]["ratio"]["median"],
    "vector env N = 4096 [car-s/s]": lambda r: r["vector env"]["car-seconds per second"][
        "4096" if "4096" in r["vector env"]["car-seconds per second"] else 4096
    ]["median"],
    "PPO env share": lambda r: r["ppo"]["MRQuarterCar-v0"]["env share"]["median"],
    "start-up warm [s]": lambda r: r["startup"]["import + first reset + step [s]"]["median"],
}


if __name__ == "__main__":
    main()
