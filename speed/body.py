"""The half and full car's speed floors, against CartPole-v1 measured in the same run.

    python -m speed.body [--quick] [--record]

1. the single environment through ``gym.make`` (random actions) of ``MRHalfCar-v0`` and
   ``MRFullCar-v0`` against CartPole-v1 through ``gym.make``, alternating: steps/s and their
   ratio (floor: the full car at least 0.5 times CartPole-v1);
2. the full car's native vector environment at N = 64, 256, 1024: car-steps/s (cars x steps
   per second, four dampers a car), and at N = 1024 their ratio to CartPole-v1's single-env
   steps/s (floor: at least 1).

Writes ``speed/results/latest/body.json`` (not tracked), or with ``--record`` the tracked
``speed/results/body.json``. Each figure is the median of its repetitions, the spread beside.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from speed.run import spread, steps_per_second

RESULTS = Path(__file__).with_name("results")
#: The floors: (figure, the smallest ratio to CartPole-v1's single-env steps/s).
FLOORS = {"full car single env": 0.5, "full car vector env, N = 1024": 1.0}


def vector(sizes: list[int], steps: int, repeats: int) -> dict[str, dict[str, float]]:
    curve = {}
    for n in sizes:
        rates = []
        for _ in range(repeats):
            envs = gym.make_vec("MRFullCar-v0", num_envs=n, vectorization_mode="vector_entry_point")
            envs.reset(seed=0)
            actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 4)).astype(np.float32)
            envs.step(actions[0])  # warm: loads the cached parallel kernel
            start = time.perf_counter()
            for a in actions:
                envs.step(a)
            rates.append(n * steps / (time.perf_counter() - start))
        curve[str(n)] = spread(rates)
    return curve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, one repetition")
    parser.add_argument("--record", action="store_true", help="write speed/results/body.json")
    args = parser.parse_args()
    repeats, steps = (1, 2000) if args.quick else (3, 10000)
    single: dict[str, list[float]] = {"MRHalfCar-v0": [], "MRFullCar-v0": [], "CartPole-v1": []}
    for _ in range(repeats):  # alternate
        for env_id in single:
            single[env_id].append(steps_per_second(env_id, steps))
    cartpole = float(np.median(single["CartPole-v1"]))
    sizes = [64, 256] if args.quick else [64, 256, 1024]
    curve = vector(sizes, 30 if args.quick else 100, repeats)
    ratios = {
        "half car single env": float(np.median(single["MRHalfCar-v0"])) / cartpole,
        "full car single env": float(np.median(single["MRFullCar-v0"])) / cartpole,
    }
    if "1024" in curve:
        ratios["full car vector env, N = 1024"] = curve["1024"]["median"] / cartpole
    report = {
        "machine": f"{platform.machine()}, {platform.python_version()}",
        "single env steps/s": {k: spread(v) for k, v in single.items()},
        "full car vector env car-steps/s": curve,
        "ratios to CartPole-v1 single-env steps/s": ratios,
    }
    for figure, floor in FLOORS.items():
        ratio = report["ratios to CartPole-v1 single-env steps/s"].get(figure)
        if ratio is not None:
            verdict = "meets" if ratio >= floor else "MISSES"
            print(f"{figure}: {ratio:.2f} x CartPole-v1 ({verdict} the floor of {floor:g})")
    print(json.dumps(report, indent=1))
    folder = RESULTS if args.record else RESULTS / "latest"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "body.json").write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
