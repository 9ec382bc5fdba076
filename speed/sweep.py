"""A sweep trial's training throughput on Ray against a plain ``mr-suspension train``.

    python -m speed.sweep [--timesteps 300000] [--repeats 2] [--record]

Trains the same PPO run (the shipped agent's recipe: Kalman observation, 16 cars; its own
evaluations and checkpoints) once plainly, in this process, and once as the single trial of a
sweep on a local Ray with every CPU given to it, alternately ``repeats`` times; prints the
environment steps per second of the training call in each and their ratio (the issue's goal:
the trial within 10 % of the plain run). The trial's figure is the one it reports to Ray Tune
(``steps_per_second``: its steps over the wall time of its ``train`` call, set-up included, as
for the plain run). ``--record`` writes the figures to ``speed/results/sweep.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import yaml

from mr_suspension_env.agents.sweep import sweep, trials
from mr_suspension_env.agents.train import train

RECORD = Path(__file__).with_name("results") / "sweep.json"
ENV_KWARGS = {"observation": "kalman", "reward_weights": {"rattle": 0.45}}


def plain(timesteps: int, folder: Path) -> float:
    """Steps trained (a rollout may pass the budget) per second of the train call."""
    start = time.perf_counter()
    run = train("ppo", timesteps, 0, ENV_KWARGS, out=folder, eval_freq=100_000,
                checkpoint_freq=100_000, progress_bar=False)  # fmt: skip
    seconds = time.perf_counter() - start
    return yaml.safe_load((run / "config.yaml").read_text())["timesteps_trained"] / seconds


def on_ray(timesteps: int, folder: Path) -> float:
    cpus = os.cpu_count() or 1
    settings = {
        "sweep": str(folder), "timesteps": timesteps, "env_kwargs": ENV_KWARGS, "design": {},
        "hyperparams": None, "eval_freq": 100_000, "n_eval": 16, "checkpoint_freq": 100_000,
        "scenario": "C@20", "scenarios": "C@20", "controllers": "none", "benchmark_seeds": 2,
        "episode_length": 2.0, "cpus_per_trial": cpus, "command": "python -m speed.sweep",
    }  # fmt: skip
    (result,) = sweep(folder, settings, trials(["ppo"], 1, ["exact"]), cpus=cpus)
    if result["error"]:
        raise RuntimeError(result["error"])
    return result["metrics"]["steps_per_second"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=300_000)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--record", action="store_true", help="write speed/results/sweep.json")
    args = parser.parse_args()
    rates: dict[str, list[float]] = {"plain": [], "ray": []}
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(args.repeats):
            for name, run in (("plain", plain), ("ray", on_ray)):
                rates[name].append(run(args.timesteps, Path(scratch) / f"{name}-{k}"))
                print(f"{name:5s} run {k + 1}: {rates[name][-1]:.0f} steps/s", flush=True)
    best = {name: max(values) for name, values in rates.items()}
    ratio = best["ray"] / best["plain"]
    print(f"best of {args.repeats}: plain {best['plain']:.0f} steps/s, trial on Ray "
          f"{best['ray']:.0f} steps/s: ratio {ratio:.3f} (goal >= 0.9)")  # fmt: skip
    if args.record:
        record = {"timesteps": args.timesteps, "steps_per_second": rates, "ratio": ratio}
        RECORD.write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
