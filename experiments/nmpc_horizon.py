"""What the length of road preview is worth: the nonlinear MPC's share of the clairvoyant bound
against the preview sensor's horizon, with what a car can measure and with the exact road.

ISO 8608 class C at 20 m/s, 20 s, the 16 evaluation roads (seeds 1,000,000-1,000,015, those
of the recorded bound), ANFIS damper, default vehicle, the NMPC at its default settings (plan
horizon, re-planning, iterations, weights; the road beyond the sensor's reach held at its last
reading):

* ``nmpc-preview``: the Kalman estimate, a preview sensor reaching the horizon with the
  default's spacing (25 ms) and noise (1 mm);
* ``nmpc-preview [privileged]``: the true state and the exact road up to the horizon
  (``road_ahead.exact_preview``).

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
from mr_suspension_env.benchmark.bound import FIGURES
from mr_suspension_env.benchmark.protocol import EVALUATION_SEEDS_FROM, parse_scenario
from mr_suspension_env.benchmark.stats import paired_change
from mr_suspension_env.controllers.evaluate import Policy, run_policies
from mr_suspension_env.controllers.nmpc import NMPC
from mr_suspension_env.controllers.road_ahead import exact_preview
from mr_suspension_env.sensors import PreviewSpec

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = list(range(EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 16))
SCENARIO = parse_scenario("C@20")
HORIZONS = (0.05, 0.1, 0.25, 0.5)
SPACING = PreviewSpec().horizon / (PreviewSpec().points - 1)  # the default sensor's, 25 ms


def sensors(horizon: float) -> dict[str, tuple[str, PreviewSpec]]:
    """The variants' observation and preview sensor at ``horizon`` [s]."""
    measured = PreviewSpec(horizon=horizon, points=round(horizon / SPACING) + 1)
    return {"nmpc-preview": ("kalman", measured),
            "nmpc-preview [privileged]": ("privileged", exact_preview(horizon))}  # fmt: skip


def change_against(metrics: dict, policy: str, figure: str) -> tuple[float, float]:
    """The paired change of ``figure`` of ``policy`` against 0 A on the same roads and its 95 %
    half-width, as shares of 0 A's mean (as compare's tables give them)."""
    base = metrics["0 A"][figure]
    change, half = paired_change(metrics[policy][figure], base)
    return change / float(np.mean(base)), half / float(np.mean(base))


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
            changes = {f: change_against(metrics, variant, f) for f in FIGURES}
            bound = change_against(metrics, "bound", "weighted_rms")[0]
            rows.append({
                "horizon_s": horizon, "variant": variant,
                **{f"{f}_change": value for f, (value, _) in changes.items()},
                "weighted_rms_half_width": changes["weighted_rms"][1], "bound_change": bound,
                "share": changes["weighted_rms"][0] / bound,
                "plan_ms_per_period": 1e3 * made[0].plan_time_per_period(),
                "settings": made[0].parameters(),
                "per_seed": {name: {f: metrics[name][f].tolist() for f in FIGURES}
                             for name in ("0 A", variant, "bound")},
            })  # fmt: skip
            print(json.dumps({k: v for k, v in rows[-1].items() if k != "per_seed"}), flush=True)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "nmpc_horizon.json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = [
        "# The NMPC's share of the clairvoyant bound against the preview horizon",
        "",
        "`python experiments/nmpc_horizon.py`: C@20, 20 s, the 16 evaluation roads; a_w change "
        "against 0 A on the same roads (paired, in % of 0 A's mean, 95 % interval, as compare's "
        "tables) and its share of the comfort bound's "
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
            f"| {row['horizon_s']:g} | {row['variant']} | {100 * row['weighted_rms_change']:+.1f} "
            f"± {100 * row['weighted_rms_half_width']:.1f} % | {100 * row['share']:.0f} % | "
            f"{100 * row['deflection_rms_change']:+.1f} % | "
            f"{100 * row['dynamic_tyre_load_rms_change']:+.1f} % | "
            f"{row['plan_ms_per_period']:.2f} |"
        )
    (RESULTS / "nmpc_horizon.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
