"""What the length of road preview is worth: the nonlinear MPC's share of the clairvoyant bound
against the preview sensor's horizon, with what a car can measure and with the exact road.

ISO 8608 class C at 20 m/s, 20 s, the 16 evaluation roads (seeds 1,000,000-1,000,015, those
of the recorded bound), ANFIS damper, default vehicle, the NMPC at its default settings (plan
horizon, re-planning, iterations, weights; the road beyond the sensor's reach held at its last
reading):

* ``nmpc-preview``: the Kalman estimate, a preview sensor reaching the horizon with the
  default's spacing (25 ms) and noise (1 mm);
* ``nmpc-preview [privileged]``: the true state and the exact road up to the horizon
  (``nmpc.exact_preview``).

Each row: the paired a_w change against 0 A on the same roads (95 % interval), its share of
the comfort bound's change (the recorded bound's commands replayed on the same roads), and
the wall time of planning per control period of one car on this 2-core machine.

    python experiments/nmpc_horizon.py     # about 15 min; writes results/nmpc_horizon.{json,md}
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import mr_suspension_env.controllers as c
from mr_suspension_env.benchmark import bounds
from mr_suspension_env.benchmark.protocol import EVALUATION_SEEDS_FROM, parse_scenario
from mr_suspension_env.benchmark.stats import paired_change
from mr_suspension_env.controllers.evaluate import Policy, run_policies
from mr_suspension_env.controllers.nmpc import NMPC, exact_preview
from mr_suspension_env.sensors import PreviewSpec

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = list(range(EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 16))
SCENARIO = parse_scenario("C@20")
HORIZONS = (0.05, 0.1, 0.25, 0.5)
STEP = 0.002  # the default environment's nominal RK4 step [s]
SPACING = PreviewSpec().horizon / (PreviewSpec().points - 1)  # the default sensor's, 25 ms


def sensors(horizon: float) -> dict[str, tuple[str, PreviewSpec]]:
    """The variants' observation and preview sensor at ``horizon`` [s]."""
    measured = PreviewSpec(horizon=horizon, points=round(horizon / SPACING) + 1)
    return {"nmpc-preview": ("kalman", measured),
            "nmpc-preview [privileged]": ("privileged", exact_preview(horizon, STEP))}  # fmt: skip


def main() -> None:
    _, commands = bounds.load(bounds.RECORDED / bounds.file_name(SCENARIO))
    road = SCENARIO.env_kwargs()
    rows = []
    for horizon in HORIZONS:
        for variant, (observation, spec) in sensors(horizon).items():
            made: list[NMPC] = []

            def make(env, made=made):
                made.append(NMPC(env))
                return made[-1]

            policies = [
                Policy("0 A", lambda env: c.Constant(env, 0.0), observation=observation),
                Policy(variant, make, observation=observation),
                Policy("bound", lambda env: bounds.Replay(env, commands["comfort"]),
                       observation=observation),
            ]  # fmt: skip
            metrics = run_policies(policies, SEEDS, preview=spec, **road)[0]
            aw = {name: metrics[name]["weighted_rms"] for name in ("0 A", variant, "bound")}
            change, half = paired_change(aw[variant] / aw["0 A"], np.ones(len(SEEDS)))
            bound_change = float(np.mean(aw["bound"] / aw["0 A"] - 1))
            nmpc = made[0]
            rows.append({
                "horizon_s": horizon, "variant": variant, "a_w_change": change,
                "a_w_half_width": half, "bound_change": bound_change,
                "share": change / bound_change,
                "deflection_change": float(np.mean(metrics[variant]["deflection_rms"]
                                                   / metrics["0 A"]["deflection_rms"] - 1)),
                "tyre_load_change": float(np.mean(metrics[variant]["dynamic_tyre_load_rms"]
                                                  / metrics["0 A"]["dynamic_tyre_load_rms"] - 1)),
                "plan_ms_per_period": 1e3 * nmpc.plan_time_per_period(),
                "settings": nmpc.parameters(),
            })  # fmt: skip
            print(json.dumps(rows[-1]), flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "nmpc_horizon.json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = [
        "# The NMPC's share of the clairvoyant bound against the preview horizon",
        "",
        "`python experiments/nmpc_horizon.py`: C@20, 20 s, the 16 evaluation roads; a_w change "
        "against 0 A on the same roads (95 % interval) and its share of the comfort bound's "
        f"({100 * rows[0]['bound_change']:+.1f} %); deflection and tyre load changes; wall "
        "time of planning per control period of one car (2-core machine). The NMPC at its "
        f"default settings ({json.dumps(rows[0]['settings'])}).",
        "",
        "| preview horizon [s] | policy | a_w against 0 A | share of the bound | deflection "
        "| tyre load | plan time per period [ms] |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['horizon_s']:g} | {row['variant']} | {100 * row['a_w_change']:+.1f} ± "
            f"{100 * row['a_w_half_width']:.1f} % | {100 * row['share']:.0f} % | "
            f"{100 * row['deflection_change']:+.1f} % | {100 * row['tyre_load_change']:+.1f} % "
            f"| {row['plan_ms_per_period']:.2f} |"
        )
    (RESULTS / "nmpc_horizon.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
