"""Does domain randomisation make an agent lose less off its design model? Paired, per road.

Drives two agents (the one trained on the exact model and the one trained with domain
randomisation) and 0 A in every case of the model-mismatch test
(:func:`mr_suspension_env.benchmark.robustness.cases`) on the benchmark's evaluation roads of
the headline scenario. Per road and agent, a figure's change against the case's own 0 A
(x / x_0A - 1) minus the same change in the design case is the agent's loss from the mismatch
on that road; the table gives, per case and figure, the mean over the roads of the randomised
agent's loss minus the exact agent's, with its 95 % Student-t interval (negative: the randomised
agent loses less).

    python experiments/robust_agents.py agents/shipped/ppo-kalman \\
        experiments/results/ppo-kalman-randomised > experiments/results/robustness/agents.md
"""

from __future__ import annotations

import argparse

import numpy as np

from mr_suspension_env.agents.policy import agent_policy
from mr_suspension_env.benchmark.protocol import (
    EVALUATION_SEEDS_FROM,
    parse_scenario,
    passive_policies,
)
from mr_suspension_env.benchmark.robustness import cases
from mr_suspension_env.benchmark.runner import compare
from mr_suspension_env.benchmark.stats import interval

FIGURES = {"weighted_rms": "a_w", "deflection_rms": "deflection", "dynamic_tyre_load_rms": "tyre"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("exact", help="run folder of the agent trained on the exact model")
    parser.add_argument("randomised", help="run folder of the agent trained with randomisation")
    parser.add_argument("--scenario", default="C@20")
    parser.add_argument("--seeds", type=int, default=16)
    args = parser.parse_args()
    scenario = parse_scenario(args.scenario)
    seeds = list(range(EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + args.seeds))
    exact = agent_policy(args.exact, "exact")
    randomised = agent_policy(args.randomised, "randomised")
    zero = passive_policies([0.0])[0]
    design = {"damper": "anfis", "vehicle": "suv"}
    # per case, agent and figure: the per-road change against the case's 0 A
    changes: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    for name, change in cases(design["damper"], design["vehicle"]).items():
        result = compare([scenario], [zero, exact, randomised], seeds, **{**design, **change})
        table = result.metrics[scenario.name]
        changes[name] = {
            agent.name: {
                figure: table[agent.name][figure] / table[zero.name][figure] - 1.0
                for figure in FIGURES
            }
            for agent in (exact, randomised)
        }
    print(f"Randomised agent's loss from the mismatch minus the exact agent's, on "
          f"{scenario.label} ({args.seeds} roads, seeds {seeds[0]}-{seeds[-1]}): per road, "
          "each agent's change against the case's 0 A minus its change in the design case; "
          "mean over the roads in percentage points, ± 95 % interval (negative: the randomised "
          "agent loses less). Each agent's own loss follows in brackets (exact, "
          "randomised). The first row compares the agents on the design model itself: the "
          "randomised agent's change against 0 A minus the exact agent's (each agent's own in "
          "brackets).")  # fmt: skip
    print()
    print("| case | " + " | ".join(FIGURES.values()) + " |")
    print("|---" * (len(FIGURES) + 1) + "|")
    design = changes["design"]
    cells = []
    for figure in FIGURES:  # on the design model: the randomised agent against the exact one
        mean, half = interval(100 * (design["randomised"][figure] - design["exact"][figure]))
        own = ", ".join(f"{100 * design[a][figure].mean():+.1f}" for a in ("exact", "randomised"))
        cells.append(f"{mean:+.1f} ± {half:.1f} ({own})")
    print("| design: the change against 0 A, randomised minus exact | " + " | ".join(cells) + " |")
    for name, by_agent in changes.items():
        if name == "design":
            continue
        cells = []
        for figure in FIGURES:
            loss = {
                agent: by_agent[agent][figure] - changes["design"][agent][figure]
                for agent in ("exact", "randomised")
            }
            mean, half = interval(100 * (loss["randomised"] - loss["exact"]))
            own = ", ".join(f"{100 * loss[a].mean():+.1f}" for a in ("exact", "randomised"))
            cells.append(f"{mean:+.1f} ± {half:.1f} ({own})")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
