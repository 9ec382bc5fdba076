"""Tune the half and full car's nonlinear MPC (``BodyNMPC``) for its two rows of the body
cars' ``compare --preview``: ``nmpc-preview`` (the look-ahead sensor at every wheel) and
``nmpc-wheelbase`` (the rear wheels' road from the front wheels' estimate, no look-ahead
sensor).

The full car on ISO 8608 class C at 20 m/s, 10 s episodes, road seeds 0-7 (the tuning range;
evaluation seeds start at 1,000,000), the ANFIS damper, the whole body's Kalman estimate.
Each variant tries its grid (:data:`GRID`); objective, as ``tune_nmpc.py``'s: the least mean
a_w ratio against 0 A among the settings whose mean RMS deflection and tyre load ratios are no
worse than 0 A's. The chosen settings are the rows' in ``benchmark/protocol.py``.

    python experiments/tune_body_nmpc.py   # about 20 min; writes results/tuning-body-nmpc.md
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from mr_suspension_env.benchmark.bounds import BodyReplay
from mr_suspension_env.controllers import BodyNMPC
from mr_suspension_env.controllers.evaluate import Policy, run_policies

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = list(range(8))
LENGTH = 10.0
ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0, "episode_length": LENGTH}
FIGURES = ("weighted_rms", "deflection_rms", "dynamic_tyre_load_rms")
#: variant -> the settings tried (horizon [s], replan [s], deflection weight)
GRID = {
    "nmpc-preview": [(0.4, 0.1, 0.1), (0.4, 0.1, 0.0), (0.3, 0.1, 0.1), (0.5, 0.1, 0.1)],
    "nmpc-wheelbase": [(0.15, 0.05, 0.1), (0.15, 0.05, 0.0), (0.2, 0.05, 0.0), (0.1, 0.05, 0.0)],
}
PREVIEW = {"nmpc-preview": True, "nmpc-wheelbase": "wheelbase"}


def main() -> None:
    zeros = np.zeros((len(SEEDS), round(LENGTH / 0.01), 4))
    policies = [Policy("0 A", lambda env: BodyReplay(env, zeros), observation="sensors")]
    settings = {}
    for variant, grid in GRID.items():
        for horizon, replan, deflection in grid:
            name = f"{variant} h={horizon} r={replan} d={deflection}"
            options = {"horizon": horizon, "replan": replan, "deflection": deflection,
                       "preview": PREVIEW[variant]}  # fmt: skip
            settings[name] = (variant, options)
            policies.append(Policy(name, lambda env, o=options: BodyNMPC(env, **o),
                                   observation="kalman-body"))  # fmt: skip
    started = time.perf_counter()
    metrics = run_policies(policies, SEEDS, car="full", preview=True, **ROAD)[0]
    took = time.perf_counter() - started
    passive = metrics["0 A"]
    lines = [
        "# Tuning the body cars' nonlinear MPC",
        "",
        f"`python experiments/tune_body_nmpc.py`: the full car, class C at 20 m/s, {LENGTH:g} s, "
        f"road seeds {SEEDS[0]}-{SEEDS[-1]}, the whole body's Kalman estimate; mean ratios "
        f"against 0 A (took {took:.0f} s).",
        "",
        "| setting | a_w | deflection | tyre load |",
        "|---|---|---|---|",
    ]
    best: dict[str, tuple[float, str]] = {}
    for name, (variant, _) in settings.items():
        ratio = [float(np.mean(metrics[name][f] / passive[f])) for f in FIGURES]
        lines.append(f"| {name} | " + " | ".join(f"{100 * (r - 1):+.2f} %" for r in ratio) + " |")
        if ratio[1] <= 1.0 and ratio[2] <= 1.0 and ratio[0] < best.get(variant, (np.inf, ""))[0]:
            best[variant] = (ratio[0], name)
    lines += ["", "Chosen (least a_w with deflection and tyre load no worse than 0 A's):", ""]
    lines += [f"- {variant}: {name}" for variant, (_, name) in best.items()]
    text = "\n".join(lines) + "\n"
    (RESULTS / "tuning-body-nmpc.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
