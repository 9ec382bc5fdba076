"""Where a single environment's step goes: the compiled ANFIS parts and the whole step.

    python -m benchmarks.kernel

Prints, for the published ANFIS damper: one force evaluation (throughput over independent
random inputs, and latency when each input depends on the previous force), one current
contraction (latency); where a step's time goes (:func:`step_layers`, microseconds); and
``gym.make`` step rates of the environment with the ANFIS and with the linear damper against
CartPole-v1 (3 runs of 50,000 pre-sampled actions each). Medians of 5 unless said.
"""

from __future__ import annotations

import statistics
import time

import gymnasium as gym
import numba
import numpy as np

import mr_suspension_env  # noqa: F401
from benchmarks.run import steps_per_second
from mr_suspension_env.envs import fast
from mr_suspension_env.envs.core import QuarterCarBatch
from mr_suspension_env.envs.spec import make_config


@numba.njit(error_model="numpy")
def _throughput(p, xs, vs):
    sc = np.empty(int(p[fast.SCRATCH]))
    fast._anfis_prepare(p, sc, 0.4)
    total = 0.0
    for k in range(xs.size):
        total += fast._anfis(p, sc, xs[k], vs[k], 0.0)[0]
    return total


@numba.njit(error_model="numpy")
def _latency(p, n):
    sc = np.empty(int(p[fast.SCRATCH]))
    fast._anfis_prepare(p, sc, 0.4)
    v, total = 0.1, 0.0
    for _ in range(n):
        force = fast._anfis(p, sc, 0.01, v, 0.0)[0]
        v = 0.1 + 1e-9 * force  # the next input waits for this force
        total += force
    return total


@numba.njit(error_model="numpy")
def _prepare_latency(p, n):
    sc = np.empty(int(p[fast.SCRATCH]))
    i, total = 0.4, 0.0
    for _ in range(n):
        fast._anfis_prepare(p, sc, i)
        i = 0.4 + 1e-12 * sc[-1]
        total += sc[-1]
    return total


def median_ns(run, count: int) -> float:
    run()
    times = []
    for _ in range(5):
        start = time.perf_counter()
        run()
        times.append((time.perf_counter() - start) / count * 1e9)
    return statistics.median(times)


@numba.njit
def _periods(kernel, p, state, keys, road, actions, out, work):
    action = np.zeros(1)
    for a in actions:
        action[0] = a
        kernel(p, state, keys, road, action, 1, out, work)


def step_layers(steps: int = 5_000, rounds: int = 20) -> dict[str, float]:
    """Microseconds per step, medians of interleaved rounds: the compiled period alone (in a
    compiled loop), the environment through gym.make with the batch's step replaced by
    nothing (the Python around the physics), the environment, and CartPole-v1."""
    env, bare, cartpole = (
        gym.make(name) for name in ("MRQuarterCar-v0", "MRQuarterCar-v0", "CartPole-v1")
    )
    for e in (env, bare, cartpole):
        e.reset(seed=0)
        e.action_space.seed(0)
    bare.unwrapped.batch.step = lambda action: None
    batch = env.unwrapped.batch
    actions = [env.action_space.sample() for _ in range(steps)]
    moves = [cartpole.action_space.sample() for _ in range(steps)]
    values = np.array(actions, dtype=float).ravel()
    args = (batch.packed, batch.state, batch.keys, batch._no_road, values, batch.out, batch._work)
    _periods(batch._kernel, *args)

    def drive(e, chosen):
        for a in chosen:
            _, _, terminated, truncated, _ = e.step(a)
            if terminated or truncated:
                e.reset()

    runs = {
        "compiled period, one car, in a compiled loop": lambda: _periods(batch._kernel, *args),
        "environment step without the physics (gym.make)": lambda: drive(bare, actions),
        "environment step (gym.make)": lambda: drive(env, actions),
        "CartPole-v1 step (gym.make)": lambda: drive(cartpole, moves),
    }
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append((time.perf_counter() - start) / steps * 1e6)
    return {name: statistics.median(values) for name, values in times.items()}


def main() -> None:
    batch = QuarterCarBatch(make_config(), 1)
    p, n = batch.packed, 1_000_000
    rng = np.random.default_rng(0)
    xs, vs = rng.uniform(-0.03, 0.03, n), rng.uniform(-0.3, 0.3, n)
    print(f"ANFIS force, throughput [ns]: {median_ns(lambda: _throughput(p, xs, vs), n):.0f}")
    print(f"ANFIS force, latency [ns]: {median_ns(lambda: _latency(p, n), n):.0f}")
    print(f"current contraction, latency [ns]: {median_ns(lambda: _prepare_latency(p, n), n):.0f}")
    for name, value in step_layers().items():
        print(f"{name} [us]: {value:.2f}")
    for _ in range(3):
        anfis = steps_per_second("MRQuarterCar-v0", 50_000)
        linear = steps_per_second("MRQuarterCar-v0", 50_000, damper="linear")
        cartpole = steps_per_second("CartPole-v1", 50_000)
        print(
            f"steps/s: anfis {anfis:,.0f}, linear {linear:,.0f}, CartPole-v1 {cartpole:,.0f} "
            f"(ratios {anfis / cartpole:.2f}, {linear / cartpole:.2f})"
        )


if __name__ == "__main__":
    main()
