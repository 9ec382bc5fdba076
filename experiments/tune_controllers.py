"""Tune the classical controllers' gains for the default vehicle and road.

Search: every combination of the grid below, each driving the same 16 road realisations
(ISO 8608 class C at 20 m/s, 20 s, road seeds 0-15: the tuning range, disjoint from the
evaluation seeds from 1,000,000 up), ANFIS damper, the true state (``observation=
"privileged"``).

Objective, for each controller: the least mean Wk-weighted RMS body acceleration among the
settings whose RMS deflection and RMS dynamic tyre load are no worse than at a constant 0 A
on the same roads (paired means of the per-road ratios <= 1). Where no setting meets both,
the one with the smallest worse of the two ratios is taken and the table says so. The chosen
settings are the controllers' defaults in ``controllers/``.

With ``--car full`` the quarter-car laws run on each corner of the full car
(``PerCorner``; its default road, isotropic class C tracks at 20 m/s; the seat's a_w, the
corners' RMS deflection and tyre load): the chosen settings are the half and full car's in
the benchmark (``BODY_CONTROLLERS``). The body LQR has its own, ``tune_body_lqr.py``.

    python experiments/tune_controllers.py              # about 10 min; writes results/tuning.md
    python experiments/tune_controllers.py --car full   # about 5 min; results/tuning-full.md
"""

from __future__ import annotations

import argparse
import itertools
import math
from pathlib import Path

import numpy as np

import mr_suspension_env.controllers as c
from mr_suspension_env.controllers.evaluate import rollout

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = range(16)
ENV = {"observation": "privileged"}
ON = (0.05, 0.1, 0.2, 0.3, 0.4, 0.6, 0.8)
LQR_GRID = {
    "deflection": (0.0, 0.03, 0.1),
    "tyre_load": (0.0, 0.1, 0.3),
    "force": (0.1, 0.3, 1.0, 3.0),
}
GRIDS = {
    "SkyhookOnOff": (c.SkyhookOnOff, {"on_current": ON}),
    "Skyhook": (c.Skyhook, {"c_sky": (500.0, 1e3, 1.5e3, 2e3, 2.5e3, 3e3, 4e3, 6e3)}),
    "Groundhook": (c.Groundhook, {"c_gnd": (250.0, 500.0, 1000.0, 2000.0, 4000.0)}),
    "HybridSkyGround": (
        c.HybridSkyGround,
        {"c": (1000.0, 2000.0, 3000.0, 4000.0), "alpha": (0.25, 0.5, 0.75, 0.9)},
    ),
    "ADD": (c.ADD, {"on_current": ON}),
    "SHADD": (
        c.SHADD,
        {"alpha": tuple(2 * math.pi * f for f in (0.25, 0.5, 1.0, 2.0, 4.0)), "on_current": ON},
    ),
    "LQR (clipped)": (c.LQR, {**LQR_GRID, "mapping": ("clipped",)}),
    "LQR (continuous)": (c.LQR, {**LQR_GRID, "mapping": ("continuous",)}),
}


#: The laws of the full car's run (--car full): the per-corner ones.
PER_CORNER = ("SkyhookOnOff", "Skyhook", "Groundhook", "HybridSkyGround", "ADD", "SHADD")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--car", choices=("quarter", "full"), default="quarter")
    full = parser.parse_args().car == "full"
    env_kwargs = {**ENV, "car": "full"} if full else ENV
    grids = {name: GRIDS[name] for name in PER_CORNER} if full else GRIDS
    out = "tuning-full" if full else "tuning"

    def build(cls, **setting):
        if full:
            return lambda env: c.PerCorner(env, cls, **setting)
        return lambda env: cls(env, **setting)

    soft = rollout(build(c.Constant, current=0.0), SEEDS, **env_kwargs)
    where = ("the full car (each law on every corner), its default road: isotropic "
             if full else "default vehicle, ")  # fmt: skip
    lines = [
        "# Tuned gains of the classical controllers" + (" on the full car" if full else ""),
        "",
        f"`python experiments/tune_controllers.py{' --car full' if full else ''}`: ANFIS "
        f"damper, {where}ISO 8608 class C at 20 m/s, 20 s, road seeds 0-15 (tuning range), "
        "true state. Ratios are paired means over the 16 roads against a constant 0 A (a_w: "
        "Wk-weighted RMS body acceleration, d: RMS deflection, tyre: RMS dynamic tyre load). "
        "Objective: least a_w with d and tyre no worse than at 0 A.",
        "",
        f"0 A on these roads: a_w {soft['weighted_rms'].mean():.3f} m/s^2, d "
        f"{1e3 * soft['deflection_rms'].mean():.2f} mm, tyre "
        f"{100 * soft['dynamic_tyre_load_rms'].mean():.1f} %.",
        "",
        "| controller | chosen setting | a_w | d | tyre | meets the constraint | settings tried |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, (cls, grid) in grids.items():
        results = []
        for values in itertools.product(*grid.values()):
            setting = dict(zip(grid, values, strict=True))
            run = rollout(build(cls, **setting), SEEDS, **env_kwargs)
            ratio = {
                key: float(np.mean(run[key] / soft[key]))
                for key in ("weighted_rms", "deflection_rms", "dynamic_tyre_load_rms")
            }
            results.append((setting, ratio))
            print(name, setting, {k: round(v, 4) for k, v in ratio.items()}, flush=True)
        feasible = [
            r for r in results
            if r[1]["deflection_rms"] <= 1 and r[1]["dynamic_tyre_load_rms"] <= 1
        ]  # fmt: skip
        if feasible:
            setting, ratio = min(feasible, key=lambda r: r[1]["weighted_rms"])
        else:
            setting, ratio = min(
                results,
                key=lambda r: max(r[1]["deflection_rms"], r[1]["dynamic_tyre_load_rms"]),
            )
        shown = ", ".join(
            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in setting.items()
        )
        lines.append(
            f"| {name} | {shown} | {ratio['weighted_rms']:.4f} | {ratio['deflection_rms']:.4f} "
            f"| {ratio['dynamic_tyre_load_rms']:.4f} | {'yes' if feasible else 'no'} "
            f"| {len(results)} |"
        )
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"{out}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {RESULTS / f'{out}.md'}")


if __name__ == "__main__":
    main()
