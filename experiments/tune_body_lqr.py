"""Tune the body LQR's weights on the full car, shaped (Wk/We) and unshaped.

Search: every combination of the grid below, each driving the same 16 road realisations
(``MRFullCar-v0``'s default: isotropic ISO 8608 class C tracks at 20 m/s, 20 s, road seeds
0-15: the tuning range, disjoint from the evaluation seeds from 1,000,000 up), ANFIS dampers,
the true state (``observation="privileged"``), the continuous mapping.

Objective, as ``experiments/tune_controllers.py``'s for the quarter car: the least mean
Wk-weighted RMS seat acceleration among the settings whose RMS deflection and RMS dynamic
tyre load are no worse than at a constant 0 A on the same roads (paired means of the per-road
ratios <= 1). The chosen settings are ``BodyLQR``'s defaults.

    python experiments/tune_body_lqr.py      # about 2 min; writes results/tuning-body-lqr.md
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

import mr_suspension_env.controllers as c
from mr_suspension_env.controllers.evaluate import Policy, run_policies

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = range(16)
GRID = {
    "deflection": (0.0, 0.03, 0.1, 0.3),
    "tyre_load": (0.0, 0.1, 0.3),
    "force": (0.03, 0.1, 0.3, 1.0),
    "shaped": (True, False),
}


def main() -> None:
    settings = [
        dict(zip(GRID, values, strict=True)) for values in itertools.product(*GRID.values())
    ]
    policies = [Policy("0 A", lambda env: c.PerCorner(env, c.Constant, current=0.0),
                       observation="privileged")]  # fmt: skip
    policies += [Policy(str(k), lambda env, s=s: c.BodyLQR(env, **s), observation="privileged")
                 for k, s in enumerate(settings)]  # fmt: skip
    metrics, _, _ = run_policies(policies, list(SEEDS), car="full")
    soft = metrics["0 A"]
    rows = []
    for k, setting in enumerate(settings):
        m = metrics[str(k)]
        figures = ("weighted_rms", "deflection_rms", "dynamic_tyre_load_rms")
        ratios = {name: float(np.mean(m[name] / soft[name])) for name in figures}
        rows.append((setting, ratios))
    lines = [
        "# Tuned weights of the body LQR (full car)",
        "",
        "`python experiments/tune_body_lqr.py`: ANFIS dampers, the full car's default road "
        "(isotropic ISO 8608 class C tracks at 20 m/s), 16 roads (seeds 0-15), 20 s, true "
        "state, continuous mapping. Ratios are paired means against 0 A on the same roads; "
        "admissible: deflection and tyre load ratios <= 1.",
        "",
    ]
    for shaped in (True, False):
        mine = [(s, r) for s, r in rows if s["shaped"] is shaped]
        fits = [
            (s, r) for s, r in mine if r["deflection_rms"] <= 1 and r["dynamic_tyre_load_rms"] <= 1
        ]
        best = min(fits or mine, key=lambda sr: sr[1]["weighted_rms"])
        lines += [f"## {'Shaped (Wk, We)' if shaped else 'Unshaped'}", "",
                  "| deflection | tyre_load | force | a_w | deflection | tyre load |",
                  "|---|---|---|---|---|---|"]  # fmt: skip
        for s, r in sorted(mine, key=lambda sr: sr[1]["weighted_rms"]):
            mark = " **(chosen)**" if s is best[0] else ""
            lines.append(f"| {s['deflection']} | {s['tyre_load']} | {s['force']}{mark} | "
                         f"{r['weighted_rms']:.4f} | {r['deflection_rms']:.4f} | "
                         f"{r['dynamic_tyre_load_rms']:.4f} |")  # fmt: skip
        lines.append("")
        print(f"shaped={shaped}: best {best[0]} {best[1]}")
    (RESULTS / "tuning-body-lqr.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
