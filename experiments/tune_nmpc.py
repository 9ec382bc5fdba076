"""Tune the nonlinear MPC's horizon, re-planning interval, iteration limit and penalty weights,
for each of its three variants in ``compare --preview``.

The protocol of ``tune_controllers.py``: ISO 8608 class C at 20 m/s, 20 s, road seeds 0-7 (the
tuning range; evaluation seeds start at 1,000,000), ANFIS damper, default vehicle. Variants:

* ``nmpc-preview``: the Kalman estimate, the default preview sensor (21 readings over 0.5 s,
  1 mm noise);
* ``nmpc-preview [privileged]``: the true state, the exact road (noiseless readings at every
  RK4 stage over the horizon: ``road_ahead.exact_preview``);
* ``nmpc``: the Kalman estimate, no preview (the road held).

The settings are searched one coordinate at a time from a start (the horizon, then the
re-planning interval, then the iterations, then the penalty weights), each keeping the best so
far. Objective: the least mean a_w ratio against 0 A among the settings whose RMS deflection
and RMS dynamic tyre load ratios are no worse than 0 A's; settings within 0.1 % of it
(:data:`TIE`) are a tie, won by the least plan time. The chosen settings are the rows'
in ``benchmark/protocol.py``.

    python experiments/tune_nmpc.py [VARIANT ...]   # about 25 min for all three; writes
                                                     # results/tuning_nmpc.md
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

import mr_suspension_env.controllers as c
from mr_suspension_env.benchmark.bound import FIGURES
from mr_suspension_env.controllers.evaluate import Policy, run_policies
from mr_suspension_env.controllers.nmpc import NMPC
from mr_suspension_env.controllers.road_ahead import exact_preview

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = list(range(8))
ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0, "episode_length": 20.0}
#: variant -> (observation, preview or None for the exact road of the horizon, NMPC keywords)
VARIANTS = {
    "nmpc-preview": ("kalman", True, {"preview": True}),
    "nmpc-preview [privileged]": ("privileged", None, {"preview": True}),
    "nmpc": ("kalman", True, {"preview": False}),
}
START = {"horizon": 0.25, "replan": 0.1, "iterations": 20, "deflection": 0.0, "tyre_load": 0.0}
#: a_w ratios within this of the best are a tie, which the cheaper plan wins
TIE = 1e-3
#: The coordinates in the order searched, with their values.
SEARCH = (
    ("horizon", (0.15, 0.25, 0.4)),
    ("replan", (0.05, 0.1)),
    ("iterations", (10, 20)),
    ("deflection", (0.0, 0.1)),
    ("tyre_load", (0.0, 0.1)),
)


def evaluate(variant: str, setting: dict) -> tuple[list[float], float]:
    """The mean ratios of :data:`FIGURES` against 0 A and the plan time per simulated second."""
    observation, preview, keywords = VARIANTS[variant]
    if preview is None:
        preview = exact_preview(setting["horizon"])
    made: list[NMPC] = []

    def make(env):
        made.append(NMPC(env, **setting, **keywords))
        return made[-1]

    policies = [
        Policy("0 A", lambda env: c.Constant(env, 0.0), observation=observation),
        Policy("nmpc", make, observation=observation),
    ]
    metrics = run_policies(policies, SEEDS, preview=preview, **ROAD)[0]
    ratio = [float(np.mean(metrics["nmpc"][f] / metrics["0 A"][f])) for f in FIGURES]
    return ratio, made[0].plan_seconds / (len(SEEDS) * ROAD["episode_length"])


def tune(variant: str) -> list[dict]:
    best, rows, seen = dict(START), [], {}
    for name, values in SEARCH:
        for value in values:
            setting = best | {name: value}
            key = json.dumps(setting, sort_keys=True)
            if key not in seen:
                began = time.perf_counter()
                ratio, plan = evaluate(variant, setting)
                seen[key] = {"setting": setting, "ratio": ratio, "plan_s_per_s": plan,
                             "seconds": time.perf_counter() - began}  # fmt: skip
                rows.append(seen[key])
                print(variant, setting, [round(r, 4) for r in ratio], f"plan {plan:.3f} s/s",
                      flush=True)  # fmt: skip
        feasible = [r for r in rows if r["ratio"][1] <= 1 and r["ratio"][2] <= 1] or rows
        least = min(r["ratio"][0] for r in feasible)
        near = [r for r in feasible if r["ratio"][0] <= least + TIE]
        best = dict(min(near, key=lambda r: r["plan_s_per_s"])["setting"])
    for row in rows:
        row["chosen"] = row["setting"] == best
    return rows


def main(variants: list[str]) -> None:
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise SystemExit(f"unknown variants {unknown}; choose from {list(VARIANTS)}")
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / "tuning_nmpc.json"
    recorded = json.loads(path.read_text()) if path.exists() else {}
    for variant in variants:
        recorded[variant] = tune(variant)
        path.write_text(json.dumps(recorded, indent=1) + "\n")
    lines = [
        "# Tuned settings of the nonlinear MPC",
        "",
        "`python experiments/tune_nmpc.py`: ISO 8608 class C at 20 m/s, 20 s, road seeds 0-7, "
        "ANFIS damper. Ratios: paired means over the 8 roads against 0 A. Objective: least a_w "
        "with deflection and tyre load no worse than 0 A (within 0.001 of it: the least plan "
        "time); searched one coordinate at a time "
        "(horizon, re-planning interval, iterations, penalty weights). Plan time: wall seconds "
        "of planning per simulated second of one car, on this 2-core machine.",
    ]
    for variant, rows in recorded.items():
        lines += ["", f"## {variant}", "",
                  "| horizon [s] | replan [s] | iterations | deflection | tyre load | a_w | "
                  "deflection | tyre load | plan [s/s] | chosen |",
                  "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
        for row in sorted(rows, key=lambda r: r["ratio"][0]):
            s = row["setting"]
            lines.append(
                f"| {s['horizon']:g} | {s['replan']:g} | {s['iterations']} | {s['deflection']:g} "
                f"| {s['tyre_load']:g} | "
                + " | ".join(f"{r:.4f}" for r in row["ratio"])
                + f" | {row['plan_s_per_s']:.3f} | {'yes' if row['chosen'] else ''} |"
            )
    (RESULTS / "tuning_nmpc.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:] or list(VARIANTS))
