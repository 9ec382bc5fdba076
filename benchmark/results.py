"""What a comparison measured, and the paired changes and frontier gains read from it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mr_suspension_env.benchmark.bound import GOALS
from mr_suspension_env.benchmark.bounds import bound_name
from mr_suspension_env.benchmark.protocol import (
    BODY_METRICS,
    BUMP_METRICS,
    COMFORT,
    DEFLECTION,
    METRICS,
    TYRE,
    Scenario,
    passive_policies,
)
from mr_suspension_env.benchmark.stats import (
    frontier_gains,
    interval,
    paired_change,
)
from mr_suspension_env.controllers.evaluate import Policy


@dataclass
class Result:
    """Everything a comparison measured: the per-seed metrics of every scenario and policy,
    the transmissibility and the bump time series."""

    scenarios: list[Scenario]
    policies: list[Policy]
    seeds: list[int]
    metrics: dict[str, dict[str, dict[str, np.ndarray]]]  # scenario -> policy -> metric
    frequencies: list[float] = field(default_factory=list)
    transmissibility: dict[str, np.ndarray] = field(default_factory=dict)
    bump: tuple[np.ndarray, dict[str, np.ndarray]] | None = None
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def headline(self) -> Scenario:
        return self.scenarios[0]

    @property
    def reference(self) -> str:
        """The policy changes are measured against: 0 A."""
        return passive_policies([0.0])[0].name

    def metric_names(self, scenario: Scenario) -> list[str]:
        extra = [] if scenario.random else list(BUMP_METRICS)
        if scenario.car != "quarter":
            extra += [m for m in BODY_METRICS if scenario.car == "full" or m != "roll_weighted_rms"]
        return [*METRICS, *extra]

    def change(self, scenario: str, policy: str, metric: str) -> tuple[float, float, float]:
        """The paired change of ``metric`` of ``policy`` against 0 A on the roads of
        ``scenario``, its 95 % half-width, and 0 A's mean (to express them in %)."""
        table = self.metrics[scenario]
        base = table[self.reference][metric]
        change, half = paired_change(table[policy][metric], base)
        return change, half, float(np.mean(base))

    @property
    def bounds(self) -> dict[str, str]:
        """The replayed clairvoyant bounds in the table: {figure: the bound's policy name} for
        a_w (the comfort bound) and the deflection (the deflection bound)."""
        names = {p.name for p in self.policies if p.kind == "bound"}
        wanted = {figure: bound_name(goal) for goal, figure in GOALS.items()}
        return {figure: name for figure, name in wanted.items() if name in names}

    def share(self, scenario: str, policy: str) -> dict[str, float]:
        """{figure: the policy's paired change against 0 A as a share of the bound's} for a_w
        and the deflection, on the roads of ``scenario`` (empty without bounds)."""
        out = {}
        for figure, bound in self.bounds.items():
            reached = self.change(scenario, policy, figure)[0]
            best = self.change(scenario, bound, figure)[0]
            out[figure] = reached / best if best < 0 else math.nan
        return out

    def rows(self) -> list[dict[str, Any]]:
        """One row per (scenario, policy, metric): mean, its interval, the paired change
        against 0 A, its interval and the change in % of 0 A's mean (all in SI units)."""
        out = []
        for scenario in self.scenarios:
            table = self.metrics[scenario.name]
            base = table.get(self.reference)
            for policy in self.policies:
                for metric in self.metric_names(scenario):
                    values = table[policy.name][metric]
                    mean, half = interval(values)
                    row = {
                        "scenario": scenario.name,
                        "policy": policy.name,
                        "kind": policy.kind,
                        "metric": metric,
                        "mean": mean,
                        "ci95": half,
                    }
                    if base is not None:
                        change, change_half, ref = self.change(scenario.name, policy.name, metric)
                        row |= {
                            "change": change,
                            "change_ci95": change_half,
                            "change_pct": 100 * change / ref if ref else math.nan,
                        }
                    out.append(row)
        return out

    def frontier(self) -> dict[str, dict[str, Any]]:
        """Frontier gains of every policy on the headline scenario."""
        table = self.metrics[self.headline.name]
        means = {
            name: tuple(float(np.mean(table[name][m])) for m in (COMFORT, DEFLECTION, TYRE))
            for name in table
        }
        passive = [means[p.name] for p in self.policies if p.kind == "passive"]
        if len(passive) < 2:
            return {}
        return {p.name: frontier_gains(passive, means[p.name]) for p in self.policies}
