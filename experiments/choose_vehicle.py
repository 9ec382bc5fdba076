"""Why the default vehicle is what it is: the damper's soft-to-hard range on each vehicle.

For each named vehicle (``mr_suspension_env.vehicle.VEHICLES``) and a few motion ratios
around the default, with the ANFIS damper:

* the body mode's small-signal damping ratio at 0 A and 0.8 A, from a 1 mm sine sweep of
  0.6-3 Hz in the environment (``mr_suspension_env.frequency``);
* on the default road (ISO 8608 class C at 20 m/s, 16 road seeds of the tuning range,
  500000-500015), at 0 A and 0.8 A: Wk-weighted RMS body acceleration, maximum deflection,
  bump-stop contacts, tyre lift-offs and the share of time outside the ANFIS training ellipse;
* the paired change of two simple semi-active laws against 0 A on the same roads (ADD and
  continuous skyhook at 2 kN s/m, on the true state): does the vehicle leave room for control?

Requirements: damping ratio <= 0.25 at 0 A and >= 0.5 at 0.8 A, no bump-stop
contact at 0 A, inside the training ellipse >= 95 % of the time at 0 and 0.8 A.

    python experiments/choose_vehicle.py      # under a minute warm; writes results/vehicle.md
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from mr_suspension_env import controllers
from mr_suspension_env.controllers.evaluate import rollout
from mr_suspension_env.frequency import body_mode_damping, sine_response
from mr_suspension_env.vehicle import VEHICLES, QuarterCarParams

RESULTS = Path(__file__).resolve().parent / "results"
SEEDS = 500_000  # first of 16 road seeds, in the tuning range (below 1,000,000)
CARS = 16
SWEEP = np.geomspace(0.6, 3.0, 13)


def ride(vehicle: QuarterCarParams, make) -> dict[str, np.ndarray]:
    """Episode metrics on the default road under the controller ``make(env)``."""
    return rollout(make, range(SEEDS, SEEDS + CARS), vehicle=vehicle, observation="privileged")


def main() -> None:
    base = VEHICLES["suv"]
    candidates = {name: v for name, v in VEHICLES.items()}
    for r in (0.3, 0.5):
        candidates[f"suv, r = {r}"] = dataclasses.replace(base, motion_ratio=r)
    rows = []
    for name, vehicle in candidates.items():
        zeta = []
        for current in (0.0, 0.8):
            gain = sine_response(SWEEP, current, vehicle=vehicle, observation="full")
            zeta.append(body_mode_damping(vehicle, SWEEP, gain).damping_ratio)
        soft = ride(vehicle, lambda env: controllers.Constant(env, 0.0))
        hard = ride(vehicle, lambda env: controllers.Constant(env, 0.8))
        add = ride(vehicle, controllers.ADD)
        sky = ride(vehicle, lambda env: controllers.Skyhook(env, c_sky=2000.0))

        def change(m, key, soft=soft):
            return 100 * np.mean(m[key] / soft[key] - 1)

        rows.append(
            f"| {name} | {vehicle.motion_ratio} | {zeta[0]:.2f} | {zeta[1]:.2f} "
            f"| {soft['weighted_rms'].mean():.3f} | {hard['weighted_rms'].mean():.3f} "
            f"| {1e3 * soft['deflection_max'].max():.1f} | {soft['bump_stop_contacts'].sum()} "
            f"| {soft['tyre_lift_offs'].sum()} "
            f"| {100 * soft['out_of_domain_share'].mean():.1f} "
            f"| {100 * hard['out_of_domain_share'].mean():.1f} "
            + " ".join(
                f"| {change(m, 'weighted_rms'):+.1f} / {change(m, 'deflection_rms'):+.1f} "
                f"/ {change(m, 'dynamic_tyre_load_rms'):+.1f}"
                for m in (add, sky)
            )
            + " |"
        )
        print(rows[-1], flush=True)
    head = (
        "| vehicle | r | zeta 0 A | zeta 0.8 A | a_w 0 A [m/s^2] | a_w 0.8 A | d_max 0 A [mm] "
        "| bump stops 0 A | lift-offs 0 A | outside domain 0 A [%] | outside 0.8 A [%] "
        "| ADD vs 0 A: a_w / d_rms / tyre [%] | skyhook 2 kN s/m vs 0 A [%] |\n"
        + "|---" * 13
        + "|\n"
    )
    text = (
        "# The damper's range on each vehicle\n\n"
        "`python experiments/choose_vehicle.py` (ANFIS damper; damping ratios from a 1 mm "
        "sine sweep; ride: ISO 8608 class C at 20 m/s, 20 s, road seeds 500000-500015, the "
        "true state for the two laws; d_max the largest of the 16 runs, bump stops and "
        "lift-offs summed, the rest means).\n\n" + head + "\n".join(rows) + "\n"
    )
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "vehicle.md").write_text(text)
    print(f"wrote {RESULTS / 'vehicle.md'}")


if __name__ == "__main__":
    main()
