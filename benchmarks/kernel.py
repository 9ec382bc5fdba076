"""Where a single environment's step goes: the compiled ANFIS parts and the whole step.

    python -m benchmarks.kernel

Prints, for the published ANFIS damper: one force evaluation (throughput over independent
random inputs, and latency when each input depends on the previous force), one current
contraction (latency), the compiled control period of one car, and ``gym.make`` step rates
of the environment with the ANFIS and with the linear damper against CartPole-v1 (3 runs of
50,000 pre-sampled actions each). Figures in nanoseconds or steps per second; medians of 5.
"""

from __future__ import annotations

import statistics
import time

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


def main() -> None:
    batch = QuarterCarBatch(make_config(), 1)
    p, n = batch.packed, 1_000_000
    rng = np.random.default_rng(0)
    xs, vs = rng.uniform(-0.03, 0.03, n), rng.uniform(-0.3, 0.3, n)
    print(f"ANFIS force, throughput [ns]: {median_ns(lambda: _throughput(p, xs, vs), n):.0f}")
    print(f"ANFIS force, latency [ns]: {median_ns(lambda: _latency(p, n), n):.0f}")
    print(f"current contraction, latency [ns]: {median_ns(lambda: _prepare_latency(p, n), n):.0f}")
    batch.reset(0, np.random.default_rng(0))
    action = np.zeros(1)
    args = (p, batch.state, batch.keys, batch._no_road, action, 1, batch.out, batch._work)
    steps = 100_000

    def period() -> None:
        for _ in range(steps):
            batch._kernel(*args)

    print(f"compiled control period, one car [ns]: {median_ns(period, steps):.0f}")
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
