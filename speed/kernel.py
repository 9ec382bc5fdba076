"""Step rates of the single environment per damper model, and the cold compile of the core.

    python -m speed.kernel

Prints ``gym.make`` step rates of ``MRQuarterCar-v0`` with the ANFIS, LuGre and linear
dampers and of CartPole-v1, in alternating runs of 20,000 pre-sampled actions (medians of 5),
the LuGre-to-ANFIS cost ratio, and the time to compile every kernel a user can reach with an
empty cache, in a fresh process (:mod:`speed.compile`).
"""

from __future__ import annotations

import json
import statistics

import mr_suspension_env  # noqa: F401
from speed.compile import DAMPERS, cold_compile
from speed.run import steps_per_second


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
