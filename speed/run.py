"""The speed floors, each measured in one run against this machine's own references.

    python -m speed.run [--quick] [--record]

Every floor is a ratio to a reference measured in the same run (Gymnasium's CartPole-v1,
Stable-Baselines3's DummyVecEnv), or a wall time on the machine it runs on, printed beside
CartPole-v1's step rate of the same run so that a figure from a slower machine reads as such:

1. the single environment through ``gym.make`` (default wrappers, random actions) against
   CartPole-v1 through ``gym.make``, alternating: steps/s and their ratio;
2. the native vector environment at N = 64 ... 16384 cars: car-steps/s (cars x steps per
   second), and at N = 4096 their ratio to CartPole-v1's single-env steps/s; peak memory;
3. rollout collection of Stable-Baselines3 PPO through ``NativeVecEnv`` against
   ``DummyVecEnv`` of single environments at 16 and 64 cars (:mod:`speed.collection`);
4. PPO (one env, n_steps 2048) on the environment and on Pendulum-v1: the environment's share
   of the training wall time (time inside ``env.step`` and ``reset``);
5. warm start-up in a fresh interpreter (import, ``gym.make``, first reset and step, the
   kernels cached) against the same for CartPole-v1;
6. the cold compile of every kernel from an empty cache (:mod:`speed.compile`);
7. ``mr-suspension compare`` and ``compare --quick``: wall time warm, and cold (an empty
   kernel cache: the first run after an install);
8. ``compare --quick`` beside four busy-loop processes against the same run idle: wall and
   CPU time and their loaded / idle ratios (:mod:`speed.loaded`).

Writes ``speed/results/latest/run.json`` (not tracked), or with ``--record`` the tracked
``speed/results/run.json``. ``--quick`` is a smoke run: small sizes, one repetition, no
cold compile and no default compare. Each figure is the median of its repetitions, with the
spread (min-max) beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

import mr_suspension_env  # noqa: F401
from speed.loaded import compare_command, quiet_and_loaded, timed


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


def vector_env(sizes: list[int], steps: int, repeats: int, cartpole: float) -> dict:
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
            rates.append(n * steps / (time.perf_counter() - start))
        curve[str(n)] = spread(rates)
    largest = str(max(sizes))
    return {
        "car-steps/s": curve,
        "N = 4096 / CartPole-v1 steps/s": curve["4096"]["median"] / cartpole
        if "4096" in curve
        else None,
        f"peak RSS after N = {largest} [MB]": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        / 1024,
    }


def collection(cars: list[int], timesteps: int, repeats: int) -> dict:
    import torch

    from speed.collection import measure

    torch.set_num_threads(1)  # as mr-suspension train
    measure("native", cars[0], 4096)  # warm
    out = {}
    for n in cars:
        runs: dict[str, list[float]] = {"native": [], "dummy": []}
        for _ in range(repeats):
            for kind in runs:
                runs[kind].append(measure(kind, n, timesteps)["collection_steps_per_s"])
        out[f"{n} cars"] = {
            "NativeVecEnv collection steps/s": spread(runs["native"]),
            "DummyVecEnv collection steps/s": spread(runs["dummy"]),
            "ratio": statistics.median(runs["native"]) / statistics.median(runs["dummy"]),
        }
    return out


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
    return {env_id: {k: spread(v) for k, v in r.items()} for env_id, r in results.items()}


_STARTUP = (
    "import time; t = time.perf_counter(); import gymnasium as gym{extra}; "
    "env = gym.make({env_id!r}); env.reset(seed=0); env.step(env.action_space.sample()); "
    "print(time.perf_counter() - t)"
)


def startup(repeats: int) -> dict:
    def once(env_id: str, extra: str) -> float:
        code = _STARTUP.format(env_id=env_id, extra=extra)
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        return float(done.stdout)

    ours, cartpole = [], []
    for _ in range(repeats):
        ours.append(once("MRQuarterCar-v0", ", mr_suspension_env"))
        cartpole.append(once("CartPole-v1", ""))
    return {
        "MRQuarterCar-v0 [s]": spread(ours),
        "CartPole-v1 [s]": spread(cartpole),
        "ratio": statistics.median(ours) / statistics.median(cartpole),
    }


def compare_wall(quick: bool, cold: bool) -> float:
    """Wall time [s] of ``mr-suspension compare`` (``--quick``), in a fresh process, with the
    kernel cache as it is (warm) or empty (cold)."""
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as folder:
        if cold:
            env["MR_SUSPENSION_ENV_CACHE"] = str(Path(folder) / "cache")
        return timed(compare_command(folder, quick), env)["wall [s]"]


def compare_times(quick_only: bool, repeats: int) -> dict:
    out = {}
    for quick in (True,) if quick_only else (True, False):
        name = "compare --quick" if quick else "compare"
        compare_wall(quick, cold=False)  # the kernels it needs, compiled into the cache
        warm = [compare_wall(quick, cold=False) for _ in range(repeats)]
        out[f"{name} warm [s]"] = spread(warm)
        if not quick_only:
            cold = compare_wall(quick, cold=True)
            out[f"{name} cold [s]"] = cold
            out[f"{name} first run - warm [s]"] = cold - statistics.median(warm)
    return out


#: The floors: (name, the figure of a report or None if not measured, the bound, at least?).
FLOORS: tuple[tuple[str, Callable[[dict], float | None], float, bool], ...] = (
    ("single env / CartPole-v1", lambda r: r["single env"]["ratio"]["median"], 0.8, True),
    (
        "vector env N = 4096 car-steps/s / CartPole-v1 steps/s",
        lambda r: r["vector env"]["N = 4096 / CartPole-v1 steps/s"],
        4.0,
        True,
    ),
    (
        "NativeVecEnv / DummyVecEnv collection, 64 cars",
        lambda r: r["collection"].get("64 cars", {}).get("ratio"),
        2.5,
        True,
    ),
    ("PPO env share", lambda r: r["ppo"]["MRQuarterCar-v0"]["env share"]["median"], 0.05, False),
    ("warm start-up / CartPole-v1's", lambda r: r["startup"]["ratio"], 3.0, False),
    (
        "cold compile, first gym.make + reset + step [s]",
        lambda r: r.get("compile", {}).get("first gym.make + reset + step [s]"),
        25.0,
        False,
    ),
    (
        "cold compile, all kernels [s]",
        lambda r: r.get("compile", {}).get("all kernels [s]"),
        60.0,
        False,
    ),
    ("compare warm [s]", lambda r: _median(r["compare"].get("compare warm [s]")), 60.0, False),
    (
        "compare --quick warm [s]",
        lambda r: _median(r["compare"].get("compare --quick warm [s]")),
        12.0,
        False,
    ),
    ("compare --quick loaded / idle wall", lambda r: r["loaded"]["loaded / idle wall"], 3.5, False),
    ("compare --quick loaded / idle cpu", lambda r: r["loaded"]["loaded / idle cpu"], 1.2, False),
    (
        "compare first run - warm [s]",
        lambda r: r["compare"].get("compare first run - warm [s]"),
        45.0,
        False,
    ),
)


def _median(figure: dict | None) -> float | None:
    return None if figure is None else figure["median"]


def floors(report: dict) -> list[dict]:
    rows = []
    for name, get, bound, at_least in FLOORS:
        value = get(report)
        met = None if value is None else (value >= bound if at_least else value <= bound)
        rows.append({"floor": name, "value": value, "bound": bound, "at least": at_least,
                     "met": met})  # fmt: skip
    return rows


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
    quick = args.quick
    results = Path(__file__).parent / "results"
    target = results / "run.json" if args.record else results / "latest" / "run.json"
    single = single_env(repeats=3 if quick else 5, steps=2000 if quick else 20000)
    cartpole = single["CartPole-v1 steps/s"]["median"]
    report = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}",
        "CartPole-v1 steps/s (this run)": cartpole,
        "single env": single,
        "vector env": vector_env(
            [64, 4096] if quick else [64, 256, 1024, 4096, 16384],
            steps=20 if quick else 200,
            repeats=1 if quick else 5,
            cartpole=cartpole,
        ),
        "ppo": ppo(timesteps=2048 if quick else 8192, repeats=1 if quick else 3),
        "startup": startup(repeats=2 if quick else 5),
        "compare": compare_times(quick_only=quick, repeats=1 if quick else 3),
        # last: collection trains with one torch thread, and PPO at torch's default of two
        # threads after that (and numba's parallel loop) ran four times slower on 2 cores
        "collection": collection(
            [16, 64], timesteps=8192 if quick else 65_536, repeats=1 if quick else 2
        ),
    }
    with tempfile.TemporaryDirectory() as folder:  # after the rest: nothing else running
        report["loaded"] = quiet_and_loaded(compare_command(folder), busy=4)
    if not quick:
        from speed.compile import cold_compile

        report["compile"] = cold_compile()
    report["floors"] = floors(report)
    print(json.dumps(report, indent=1))
    print(f"\nfloors (CartPole-v1 at {cartpole:,.0f} steps/s in this run):")
    for row in report["floors"]:
        relation = ">=" if row["at least"] else "<="
        value = "not measured" if row["value"] is None else f"{row['value']:.3g}"
        verdict = {True: "met", False: "MISSED", None: ""}[row["met"]]
        print(f"  {row['floor']}: {value} (floor {relation} {row['bound']:g}) {verdict}")
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
