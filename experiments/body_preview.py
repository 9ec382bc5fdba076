"""The full car's preview rows against its clairvoyant bound, corner by corner.

On the evaluation roads of ``full:C@20`` (16 roads, 20 s), every policy paired against 0 A:
``mpc``, ``mpc-wheelbase``, ``nmpc-preview`` and ``nmpc-wheelbase`` as ``compare --preview``
runs them (``BODY_CONTROLLERS``, the body's Kalman estimate), and the recorded comfort bound
replayed. For each: the change of a_w at the seat with its 95 % interval and its share of the
bound's; the change of every corner's RMS deflection and tyre load (the goals ask for none
worse than 0 A's); and for the wheelbase rows the paired change against the same controller
without it (the NMPC's with the road held, which is no row of compare), with the front and
the rear corners apart (only the rear wheels get the preview).

    python experiments/body_preview.py   # about 25 min; writes results/body_preview.md
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from mr_suspension_env.benchmark.bounds import RECORDED, BodyReplay, find
from mr_suspension_env.benchmark.protocol import (
    BODY_CONTROLLERS,
    EVALUATION_SEEDS_FROM,
    body_controller_policies,
    parse_scenario,
)
from mr_suspension_env.benchmark.stats import paired_change
from mr_suspension_env.controllers import BodyNMPC
from mr_suspension_env.controllers.body_nmpc import BODY_TUNED
from mr_suspension_env.controllers.evaluate import Policy, run_policies

RESULTS = Path(__file__).resolve().parent / "results"
SCENARIO = parse_scenario("full:C@20")
SEEDS = list(range(EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 16))
ROWS = ("mpc", "mpc-wheelbase", "nmpc-preview", "nmpc-wheelbase")
#: each wheelbase row against the same controller with the road held (the NMPC's with the
#: wheelbase row's settings, which is no row of compare)
HELD = "nmpc (road held)"
PAIRS = {"mpc-wheelbase": "mpc", "nmpc-wheelbase": HELD}
CORNERS = ("front_left", "front_right", "rear_left", "rear_right")
PER_CORNER = ("deflection_rms_corners", "dynamic_tyre_load_rms_corners")


def pct(x: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """The paired change of x against reference, in % of the reference's mean."""
    mean, half = paired_change(x, reference)
    return 100 * mean / float(np.mean(reference)), 100 * half / float(np.mean(reference))


def main() -> None:
    bound = find(RECORDED, SCENARIO, SEEDS, "anfis", "suv")
    if isinstance(bound, str):
        raise SystemExit(f"{bound}: run mr-suspension bound --scenarios {SCENARIO.name}")
    steps = bound["comfort"].shape[1]
    # the wheelbase row's settings, its horizon and re-planning interval spelled out
    held = {**BODY_CONTROLLERS["nmpc-wheelbase"][1], **BODY_TUNED["wheelbase"]}
    policies = [
        Policy("0 A", lambda env: BodyReplay(env, np.zeros((len(SEEDS), steps, 4))),
               observation="sensors"),
        Policy("bound [clairvoyant, comfort]", lambda env: BodyReplay(env, bound["comfort"]),
               observation="sensors"),
        *(p for p in body_controller_policies(ROWS, reference=False, preview=True)),
        Policy(HELD, lambda env: BodyNMPC(env, **{**held, "preview": False}),
               observation="kalman-body"),
    ]  # fmt: skip
    started = time.perf_counter()
    metrics = run_policies(policies, SEEDS, car="full", extra=PER_CORNER, preview=True,
                           **SCENARIO.env_kwargs())[0]  # fmt: skip
    took = time.perf_counter() - started
    passive = metrics["0 A"]
    best, _ = pct(metrics["bound [clairvoyant, comfort]"]["weighted_rms"], passive["weighted_rms"])
    lines = [
        "# The full car's preview rows against the bound, corner by corner",
        "",
        f"`python experiments/body_preview.py`: {SCENARIO.label}, 20 s, seeds "
        f"{SEEDS[0]:,}-{SEEDS[-1]:,}; paired changes against 0 A in % of 0 A's mean, with "
        f"their 95 % intervals (took {took:.0f} s). Settings: "
        + "; ".join(f"{name} {BODY_CONTROLLERS[name][1]}" for name in ROWS) + ".",
        "",
        "| policy | a_w | share of bound | " + " | ".join(f"deflection {c}" for c in CORNERS)
        + " | " + " | ".join(f"tyre load {c}" for c in CORNERS) + " |",
        "|---|---|---|" + "---|" * 8,
    ]  # fmt: skip
    for name in ("bound [clairvoyant, comfort]", *ROWS):
        m = metrics[name]
        aw = pct(m["weighted_rms"], passive["weighted_rms"])
        cells = [f"{aw[0]:+.1f} ± {aw[1]:.1f} %", f"{100 * aw[0] / best:.0f} %"]
        for key in PER_CORNER:
            for c in range(4):
                change = pct(m[key][:, c], passive[key][:, c])
                cells.append(f"{change[0]:+.1f} ± {change[1]:.1f} %")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "The wheelbase rows against the same controller without the wheelbase preview "
              "(paired, % of its mean; front and rear corners' mean RMS):", "",
              "| policy | against | a_w | deflection front | deflection rear | tyre load front | "
              "tyre load rear |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for name, other in PAIRS.items():
        aw = pct(metrics[name]["weighted_rms"], metrics[other]["weighted_rms"])
        cells = [f"{aw[0]:+.2f} ± {aw[1]:.2f} %"]
        for key in PER_CORNER:
            for part in (slice(0, 2), slice(2, 4)):
                x = np.sqrt(np.mean(metrics[name][key][:, part] ** 2, axis=1))
                y = np.sqrt(np.mean(metrics[other][key][:, part] ** 2, axis=1))
                change = pct(x, y)
                cells.append(f"{change[0]:+.2f} ± {change[1]:.2f} %")
        lines.append(f"| {name} | {other} | " + " | ".join(cells) + " |")
    text = "\n".join(lines) + "\n"
    (RESULTS / "body_preview.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
