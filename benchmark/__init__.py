"""The benchmark: every policy on the same evaluation roads, against the passive frontier.

* :mod:`~mr_suspension_env.benchmark.protocol`: the seeds, scenarios, metrics and the policies
  of a run (the passive frontier, the controllers, the references).
* :mod:`~mr_suspension_env.benchmark.runner`: runs the policies of a scenario on shared roads,
  and the transmissibility on sine roads.
* :mod:`~mr_suspension_env.benchmark.stats`: Student-t intervals, paired changes, frontier gains.
* :mod:`~mr_suspension_env.benchmark.results`: what a run measured, and the changes read from it.
* :mod:`~mr_suspension_env.benchmark.report`: the tables and results files;
  :mod:`~mr_suspension_env.benchmark.figures` the figures.
* :mod:`~mr_suspension_env.benchmark.cli`: ``mr-suspension compare``.
"""

from mr_suspension_env.benchmark.protocol import (
    EVALUATION_SEEDS_FROM,
    PASSIVE_CURRENTS,
    SCENARIOS,
    Scenario,
    parse_scenario,
)
from mr_suspension_env.benchmark.runner import compare
from mr_suspension_env.benchmark.stats import frontier_gains, paired_change

__all__ = [
    "EVALUATION_SEEDS_FROM",
    "PASSIVE_CURRENTS",
    "SCENARIOS",
    "Scenario",
    "compare",
    "frontier_gains",
    "paired_change",
    "parse_scenario",
]
