"""Paired changes of policies against another policy of a benchmark run (not only 0 A).

Reads the per-seed results of ``mr-suspension compare`` and prints, per random-road scenario,
each named policy's change against the reference on the same roads, in % of the reference's
mean, with its 95 % interval (:func:`mr_suspension_env.benchmark.stats.paired_change`):

    python experiments/against.py experiments/results/compare/results.json \\
        lqr-continuous agent:ppo-kalman skyhook

compares the shipped agent with the best classical controller on the recorded run.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from mr_suspension_env.benchmark.protocol import parse_scenario
from mr_suspension_env.benchmark.stats import paired_change

METRICS = {"weighted_rms": "a_w", "deflection_rms": "deflection", "dynamic_tyre_load_rms": "tyre"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="results.json of mr-suspension compare")
    parser.add_argument("reference", help="the policy to compare against")
    parser.add_argument("policies", nargs="+")
    args = parser.parse_args()
    per_seed = json.loads(Path(args.results).read_text())["per_seed"]
    for scenario, table in per_seed.items():
        if not parse_scenario(scenario).random:  # the bump has its own metrics
            continue
        for name in (args.reference, *args.policies):
            if name not in table:
                raise SystemExit(f"{name!r} is not in {args.results}; it has {sorted(table)}")
        for name in args.policies:
            cells = []
            for metric, label in METRICS.items():
                x, base = np.array(table[name][metric]), np.array(table[args.reference][metric])
                change, half = paired_change(x, base)
                scale = 100 / base.mean()
                cells.append(f"{label} {change * scale:+.1f} ± {half * scale:.1f} %")
            print(f"{scenario:6s} {name} against {args.reference}: " + ", ".join(cells))


if __name__ == "__main__":
    main()
