"""Tune the weights and horizon of the MPC that reads the road-preview sensor (``mpc-preview``).

The protocol of ``tune_controllers.py``: ISO 8608 class C at 20 m/s, 20 s, road seeds 0-15
(the tuning range), ANFIS damper, default vehicle, the true state (``observation=
"privileged"``), here with the road-preview sensor's default readings (21 points over 0.5 s,
1 mm noise). Objective: the least mean a_w ratio against 0 A among the settings whose RMS
deflection and RMS dynamic tyre load ratios are no worse than 0 A's. The chosen setting is
``mpc-preview``'s in ``benchmark/protocol.py``.

    python experiments/tune_preview_mpc.py      # about 5 min; writes results/tuning_preview_mpc.md
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

import mr_suspension_env.controllers as c
from mr_suspension_env.controllers.evaluate import rollout

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = range(16)
ENV = {"observation": "privileged", "preview": True}
GRID = {
    "horizon": (0.05, 0.1, 0.15, 0.2),
    "deflection": (0.0,),
    "tyre_load": (0.03, 0.3),
    "force": (0.1, 0.3, 1.0),
}
FIGURES = ("weighted_rms", "deflection_rms", "dynamic_tyre_load_rms")


def main() -> None:
    soft = rollout(lambda env: c.Constant(env, 0.0), SEEDS, **ENV)
    rows = []
    for values in itertools.product(*GRID.values()):
        setting = dict(zip(GRID, values, strict=True))
        run = rollout(lambda env, s=setting: c.MPC(env, preview=True, **s), SEEDS, **ENV)
        ratio = [float(np.mean(run[f] / soft[f])) for f in FIGURES]
        rows.append((setting, ratio))
        print(setting, [round(r, 4) for r in ratio], flush=True)
    feasible = [r for r in rows if r[1][1] <= 1 and r[1][2] <= 1]
    chosen = min(feasible, key=lambda r: r[1][0]) if feasible else None
    lines = [
        "# Tuned weights of the MPC with road preview",
        "",
        "`python experiments/tune_preview_mpc.py`: ISO 8608 class C at 20 m/s, 20 s, road seeds "
        "0-15, true state, road-preview sensor (21 points over 0.5 s, 1 mm noise). Ratios: "
        "paired means over the 16 roads against 0 A. Objective: least a_w with deflection and "
        "tyre load no worse than 0 A.",
        "",
        "| horizon [s] | tyre load | force | a_w | deflection | tyre load | chosen |",
        "|---|---|---|---|---|---|---|",
    ]
    for setting, ratio in sorted(rows, key=lambda r: r[1][0]):
        mark = "yes" if chosen is not None and setting == chosen[0] else ""
        lines.append(
            f"| {setting['horizon']:g} | {setting['tyre_load']:g} | {setting['force']:g} | "
            + " | ".join(f"{r:.4f}" for r in ratio)
            + f" | {mark} |"
        )
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "tuning_preview_mpc.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
