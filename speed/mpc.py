"""The MPC's solve time per control period: OSQP's wall time for all cars' problems of one
period (``MPC.solve_seconds / MPC.solves``), for the benchmark's two MPC rows.

    python -m speed.mpc [--cars 1 16] [--seconds 5]

Each configuration drives ``cars`` cars on the headline road (ISO 8608 class C at 20 m/s,
Kalman estimate, with the road-preview sensor for ``mpc-preview``) for ``seconds`` of
simulated time and prints the mean solve time per period [ms] and per car-period.
"""

from __future__ import annotations

import argparse

from mr_suspension_env.benchmark.protocol import CONTROLLERS
from mr_suspension_env.controllers.evaluate import Policy, run_policies


def measure(name: str, cars: int, seconds: float) -> float:
    """The mean OSQP time [s] per period of controller ``name`` driving ``cars`` cars."""
    cls, kwargs = CONTROLLERS[name]
    built = []

    def make(env):
        built.append(cls(env, **kwargs))
        return built[-1]

    run_policies(
        [Policy(name, make)],
        list(range(cars)),
        road="iso8608",
        road_class="C",
        speed=20.0,
        episode_length=seconds,
        preview=bool(kwargs.get("preview")),
    )
    return built[0].solve_seconds / built[0].solves


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cars", type=int, nargs="+", default=[1, 16])
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    for name in ("mpc", "mpc-preview"):
        for cars in args.cars:
            per_period = measure(name, cars, args.seconds)
            print(
                f"{name:12s} {cars:3d} cars: {1e3 * per_period:.3f} ms a period, "
                f"{1e3 * per_period / cars:.3f} ms a car-period"
            )


if __name__ == "__main__":
    main()
