"""Where the parallel stepping kernels pay: serial against parallel car-steps/s per batch size.

    python -m speed.threads [--busy 0] [--env MRQuarterCar-v0]

For each batch size N the native vector environment is stepped by the serial kernel (every
car on the calling thread) and by the parallel one (numba's ``prange`` over blocks of cars),
best of three runs each, with numba's threading layer as it is chosen in this process
(``NUMBA_THREADING_LAYER`` selects another). ``--busy`` runs that many busy loops beside it.
:data:`mr_suspension_env.engine.kernels.PARALLEL_FROM` is the batch size chosen from these
figures.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numba
import numpy as np

import mr_suspension_env  # noqa: F401
from mr_suspension_env.engine.kernels import PARALLEL_FROM, step_kernel
from speed.loaded import busy_loops

SIZES = (2, 4, 8, 16, 32, 64, 256, 1024)


def rate(env_id: str, n: int, parallel: bool, steps: int) -> float:
    """Car-steps/s of ``n`` cars stepped by the serial or the parallel kernel."""
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    batch = envs.unwrapped.batch
    body = not env_id.startswith("MRQuarterCar")
    cars = PARALLEL_FROM["body" if body else "quarter"] if parallel else 1
    batch.step_kernel = step_kernel(batch.kernels, cars, body)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, *envs.action_space.shape))
    envs.step(actions[0])
    start = time.perf_counter()
    for action in actions:
        envs.step(action)
    return n * steps / (time.perf_counter() - start)


def measure(env_id: str) -> dict:
    out = {}
    for n in SIZES:
        steps = max(50, 20_000 // n)
        serial = max(rate(env_id, n, False, steps) for _ in range(3))
        parallel = max(rate(env_id, n, True, steps) for _ in range(3))
        ratio = parallel / serial
        out[str(n)] = {"serial": serial, "parallel": parallel, "parallel / serial": ratio}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=0, help="busy loops beside (default 0)")
    parser.add_argument("--env", default="MRQuarterCar-v0", help="environment ID")
    args = parser.parse_args()
    with busy_loops(args.busy):
        figures = measure(args.env)
    report = {"env": args.env, "busy loops": args.busy,
              "threading layer": numba.threading_layer(), "threads": numba.get_num_threads(),
              "car-steps/s": figures}  # fmt: skip
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
