"""Cold compile of the simulation core, kernel by kernel, as a user first meets it.

    python -m speed.compile

In a fresh interpreter with an empty kernel cache (``MR_SUSPENSION_ENV_CACHE`` set to a new
temporary folder), for each damper model in turn, the public calls that compile each kernel:
``gym.make`` + ``reset`` (``look``), ``step`` (``step_serial``, which compiles the period),
the native vector environment's ``step`` (``step_many``), a road sampled in numpy
(``refinement``), the inverse damper model (``inverse``), the compiled force of the Kalman
filter and the LQR (``forces``) and the damper test rig (``drive``). The first figure,
``first gym.make + reset + step``, is what a user waits for after an install: the import, the
default environment's reset and its first step.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

DAMPERS = ("anfis", "lugre", "linear")

_PROGRAM = r"""
import json, sys, time
start = time.perf_counter()
import gymnasium as gym
import numpy as np
import mr_suspension_env
from mr_suspension_env.benchmark.runner import SineBank
from mr_suspension_env.dampers import make_damper
from mr_suspension_env.engine.inverse import compiled_force, current_for_force
from mr_suspension_env.engine.rig import drive

clock = [time.perf_counter()]
def lap():
    # seconds since the previous lap
    now = time.perf_counter()
    seconds, clock[0] = now - clock[0], now
    return seconds

times, first = {}, None
for name in sys.argv[1:]:
    lap()
    env = gym.make("MRQuarterCar-v0", damper=name)
    env.reset(seed=0)
    kernels = {"look": lap()}
    env.step(env.action_space.sample())
    kernels["step_serial"] = lap()
    if first is None:
        first = time.perf_counter() - start
    vec = gym.make_vec("MRQuarterCar-v0", num_envs=4, vectorization_mode="vector_entry_point",
                       damper=name)
    vec.reset(seed=0)
    lap()
    vec.step(vec.action_space.sample())
    kernels["step_many"] = lap()
    sine = gym.make("MRQuarterCar-v0", damper=name, road=SineBank(0.01, [1.0]))
    sine.reset(seed=0)
    lap()
    sine.step(sine.action_space.sample())
    kernels["refinement"] = lap()
    damper = make_damper(name)
    current_for_force(damper, [500.0], [0.0], [0.1])
    kernels["inverse"] = lap()
    compiled_force(damper)(np.zeros(1), np.full(1, 0.1), np.full((1, 1), 0.4), None)
    kernels["forces"] = lap()
    drive(damper, np.zeros(3), np.full(3, 0.1), np.full(3, 0.4), 0.01)
    kernels["drive"] = lap()
    times[name] = kernels
print(json.dumps({"first": first, "kernels": times}))
"""


def cold_compile(dampers: tuple[str, ...] = DAMPERS) -> dict:
    """Seconds to compile each kernel of each damper from an empty cache (in a fresh process),
    the totals per damper and over all, and the first gym.make + reset + step."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, MR_SUSPENSION_ENV_CACHE=cache)
        done = subprocess.run(
            [sys.executable, "-c", _PROGRAM, *dampers],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
    measured = json.loads(done.stdout.strip().splitlines()[-1])
    per_damper = {name: sum(k.values()) for name, k in measured["kernels"].items()}
    return {
        "first gym.make + reset + step [s]": measured["first"],
        "per kernel [s]": measured["kernels"],
        "per damper [s]": per_damper,
        "all kernels [s]": sum(per_damper.values()),
    }


if __name__ == "__main__":
    print(json.dumps(cold_compile(), indent=1))
