"""Step rates of the single environment per damper model, and the cold compile of the core.

    python -m speed.kernel

Prints ``gym.make`` step rates of ``MRQuarterCar-v0`` with the ANFIS, LuGre and linear
dampers and of CartPole-v1, in alternating runs of 20,000 pre-sampled actions (medians of 5),
the LuGre-to-ANFIS cost ratio, and the time to compile every kernel a user can reach (every
damper, single and vector environment) with an empty cache, in a fresh process.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile

import mr_suspension_env  # noqa: F401
from speed.run import steps_per_second

DAMPERS = ("anfis", "lugre", "linear")

_COMPILE_ALL = """
import time, numpy as np, gymnasium as gym, mr_suspension_env
times = {}
for damper in %r:
    start = time.perf_counter()
    env = gym.make("MRQuarterCar-v0", damper=damper)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    vec = gym.make_vec("MRQuarterCar-v0", num_envs=4, vectorization_mode="vector_entry_point",
                       damper=damper)
    vec.reset(seed=0)
    vec.step(vec.action_space.sample())
    times[damper] = time.perf_counter() - start
print(times)
"""


def cold_compile() -> dict[str, float]:
    """Seconds per damper to compile its kernels (single and vector) from an empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, MR_SUSPENSION_ENV_CACHE=cache)
        done = subprocess.run(
            [sys.executable, "-c", _COMPILE_ALL % (DAMPERS,)],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
    times = eval(done.stdout.strip().splitlines()[-1])  # a dict literal printed above
    return {**times, "total": sum(times.values())}


def main() -> None:
    rates: dict[str, list[float]] = {name: [] for name in (*DAMPERS, "CartPole-v1")}
    for _ in range(5):
        for damper in DAMPERS:
            rates[damper].append(steps_per_second("MRQuarterCar-v0", 20_000, damper=damper))
        rates["CartPole-v1"].append(steps_per_second("CartPole-v1", 20_000))
    medians = {name: statistics.median(r) for name, r in rates.items()}
    report = {
        "steps/s (median of 5)": medians,
        "ratio to CartPole-v1": {d: medians[d] / medians["CartPole-v1"] for d in DAMPERS},
        "LuGre step cost / ANFIS step cost": medians["anfis"] / medians["lugre"],
        "cold compile [s]": cold_compile(),
    }
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
