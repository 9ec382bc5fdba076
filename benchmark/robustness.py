"""The model-mismatch test: every policy, designed for the benchmark's model, driven on others.

A controller is built for (tuned on) the model of the run, and an agent was trained on it; in
a car the damper and the load differ from what they were designed for. ``compare
--robustness`` drives each policy of the run, built for the design model (the run's damper
and vehicle), on the headline scenario in each case of :func:`cases`: the design model
itself, the other identified damper model (ANFIS <-> LuGre: two models of the same physical
damper, each with its own errors against the measurements), a heavier and a lighter car
(sprung mass +- :data:`LOAD` of the design vehicle's: loaded and empty) and a randomised car
(every road its own draw of the vehicle and the damper's spread,
:mod:`mr_suspension_env.envs.randomisation`, the scenario's road and speed kept: the same
draw for every policy on a road). Each case is a
benchmark of its own on the same roads: changes against that case's 0 A, paired, and
frontier gains against that case's constant currents. What differs from the design case is
the policy's loss from the mismatch.

The Kalman estimate and the sensors belong to the car: in the damper and mass cases they are
the case's (the estimator is built on the model the car has); what the test mismatches is the
policy. In the randomised case the estimator keeps the design car, as a car that does not know
its draw would.
The clairvoyant bound is left out (it is computed for the design model).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from mr_suspension_env.benchmark.protocol import COMFORT, DEFLECTION, TYRE, Scenario
from mr_suspension_env.benchmark.results import Result
from mr_suspension_env.benchmark.runner import compare
from mr_suspension_env.controllers.evaluate import Policy
from mr_suspension_env.envs.spec import make_config
from mr_suspension_env.vehicle import make_vehicle

#: The heavier and the lighter car: the design vehicle's sprung mass times 1 +- LOAD.
LOAD = 0.2
#: The randomised case: the car and the damper drawn, the scenario's road and speed kept.
RANDOMISED_CAR = {"speed": None, "road_classes": None}
#: The figures of the robustness table: (metric, label).
FIGURES = ((COMFORT, "a_w"), (DEFLECTION, "deflection"), (TYRE, "tyre load"))


#: The other identified model of the same physical damper, for the package's models of it.
OTHER_MODEL = {"anfis": "lugre", "lugre": "anfis", "lugre-paper": "anfis"}


def cases(damper: Any, vehicle: Any) -> dict[str, dict[str, Any]]:
    """{case name: environment options changed from the design model} for the design damper
    and vehicle (names or instances). The damper case is there only for a damper of
    :data:`OTHER_MODEL`: the linear damper and a user's parameter file have no other model of
    the same damper in the package."""
    car = make_vehicle(vehicle)
    heavier = dataclasses.replace(car, sprung_mass=(1 + LOAD) * car.sprung_mass)
    lighter = dataclasses.replace(car, sprung_mass=(1 - LOAD) * car.sprung_mass)
    other = OTHER_MODEL.get(damper) if isinstance(damper, str) else None
    return {
        "design": {},
        **({f"damper {other}": {"damper": other}} if other else {}),
        f"sprung mass +{100 * LOAD:g} %": {"vehicle": heavier},
        f"sprung mass -{100 * LOAD:g} %": {"vehicle": lighter},
        "randomised car": {"randomise": RANDOMISED_CAR},
    }


def designed(policy: Policy, design: dict[str, Any]) -> Policy:
    """``policy`` built for the design model (``design``: environment options), whatever
    environment it then drives."""
    observation = {} if policy.observation is None else {"observation": policy.observation}
    config = make_config(**(design | policy.env_kwargs), **observation)
    return dataclasses.replace(policy, make=lambda env, made=policy.make: made(config))


def robustness(
    scenario: Scenario,
    policies: Sequence[Policy],
    seeds: Sequence[int],
    design: dict[str, Any],
    measured: Result | None = None,
) -> dict[str, Result]:
    """{case: the benchmark of ``scenario`` in that case} with every policy built for
    ``design`` (the run's environment options: damper, vehicle, ...); ``measured``, the run's
    own result with ``scenario`` as its headline, is the design case if given."""
    built = [designed(p, design) for p in policies if p.kind != "bound"]
    out = {}
    for name, change in cases(design.get("damper"), design.get("vehicle")).items():
        if name == "design" and measured is not None:
            out[name] = measured
        else:
            out[name] = compare([scenario], built, seeds, **{**design, **change})
    return out


def table(results: dict[str, Result]) -> list[list[str]]:
    """The robustness table (header first): per policy that is not a constant current (or a
    bound) and per case, the paired change against the case's 0 A of each figure and the
    comfort frontier gain with its change from the design case, in %."""
    design = results["design"]
    header = ["policy", "case", *(f"{label} vs 0 A" for _, label in FIGURES)]
    header += ["comfort gain", "change from design"]
    body = [header]
    designed_gain = design.frontier()
    scenario = design.headline.name
    for policy in design.policies:
        if policy.kind in ("passive", "bound"):
            continue
        for name, result in results.items():
            cells = [policy.name, name]
            for metric, _ in FIGURES:
                change, half, base = result.change(scenario, policy.name, metric)
                cells.append(f"{100 * change / base:+.1f} ± {100 * half / base:.1f} %")
            gain = result.frontier()[policy.name]["comfort_gain"]
            shift = gain - designed_gain[policy.name]["comfort_gain"]
            cells += [f"{100 * gain:+.1f} %", "" if name == "design" else f"{100 * shift:+.1f}"]
            body.append(cells)
    return body


def markdown(results: dict[str, Result]) -> str:
    """robustness.md: the table with what it shows."""
    design = results["design"]
    rows = table(results)
    lines = [
        f"Policies built for the design model, driven on {design.headline.label} in each case "
        f"({len(design.seeds)} roads, seeds {design.seeds[0]}-{design.seeds[-1]}): paired change "
        "against the case's own 0 A in % of its mean (± 95 % interval), and the comfort gain "
        "over the case's passive frontier with its change from the design case (points).",
        "",
        "| " + " | ".join(rows[0]) + " |",
        "|---" * len(rows[0]) + "|",
    ]
    lines += ["| " + " | ".join(row) + " |" for row in rows[1:]]
    return "\n".join(lines) + "\n"
