"""The model-mismatch test: policies are built for the design model whatever car they drive,
the design case is the benchmark itself, and the cases are the other damper model, the
design car loaded and unloaded, and a randomised car."""

from __future__ import annotations

import numpy as np
import pytest

from mr_suspension_env.benchmark.protocol import (
    EVALUATION_SEEDS_FROM,
    controller_policies,
    parse_scenario,
    passive_policies,
)
from mr_suspension_env.benchmark.robustness import cases, designed, robustness
from mr_suspension_env.benchmark.runner import compare
from mr_suspension_env.cli import main
from mr_suspension_env.dampers import AnfisDamper, LuGreDamper
from mr_suspension_env.envs.vector import MRQuarterCarVectorEnv

SEEDS = [EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 1]
DESIGN = {"damper": "anfis", "vehicle": "suv"}


def test_the_cases_are_the_other_damper_the_car_loaded_and_unloaded_and_randomised():
    found = cases("anfis", "suv")
    assert list(found) == [
        "design", "damper lugre", "sprung mass +20 %", "sprung mass -20 %", "randomised car"
    ]  # fmt: skip
    # the randomised car keeps the scenario's road and speed
    assert found["randomised car"] == {"randomise": {"speed": None, "road_classes": None}}
    assert found["sprung mass +20 %"]["vehicle"].sprung_mass == pytest.approx(540.0)  # 450 kg
    assert found["sprung mass -20 %"]["vehicle"].sprung_mass == pytest.approx(360.0)
    assert found["sprung mass -20 %"]["vehicle"].unsprung_mass == 50.0
    compact = cases("lugre", "compact")  # a 300 kg corner
    assert compact["damper anfis"] == {"damper": "anfis"}
    assert compact["sprung mass +20 %"]["vehicle"].sprung_mass == pytest.approx(360.0)


def test_a_policy_is_built_for_the_design_model_whatever_car_it_drives():
    env = MRQuarterCarVectorEnv(2, damper="lugre", observation="kalman")
    assert isinstance(env.config.damper, LuGreDamper)
    (lqr,) = controller_policies(["lqr-continuous"], reference=False)
    assert isinstance(designed(lqr, DESIGN).make(env).damper, AnfisDamper)  # the design's
    assert isinstance(lqr.make(env).damper, LuGreDamper)  # built for the car itself


def test_the_design_case_is_the_benchmark_itself():
    scenario = parse_scenario("C@20", 0.5)
    policies = passive_policies([0.0, 0.8]) + controller_policies(["skyhook"], reference=False)
    results = robustness(scenario, policies, SEEDS, DESIGN)
    plain = compare([scenario], policies, SEEDS, **DESIGN).metrics["C@20"]
    for policy in policies:
        for metric, values in plain[policy.name].items():
            np.testing.assert_array_equal(
                results["design"].metrics["C@20"][policy.name][metric], values
            )
    # the run's own result serves as the design case
    assert (
        robustness(scenario, policies, SEEDS, DESIGN, measured=results["design"])["design"]
        is (results["design"])
    )
    # on the other damper model and on the randomised car the same policy rides differently
    for case in ("damper lugre", "randomised car"):
        other = results[case].metrics["C@20"]["skyhook"]["weighted_rms"]
        assert not np.allclose(other, plain["skyhook"]["weighted_rms"])


def test_compare_robustness_writes_its_table_and_a_later_run_removes_it(tmp_path):
    args = ["compare", "--scenarios", "C@20", "--seeds", "2", "--episode-length", "0.5",
            "--controllers", "skyhook", "--no-reference", "--no-shipped", "--currents", "0,0.8",
            "--frequencies", "0", "--no-bound", "--no-progress"]  # fmt: skip
    args += ["--out", str(tmp_path)]
    assert main([*args, "--robustness"]) == 0
    table = (tmp_path / "robustness.md").read_text()
    rows = ("| skyhook | design |", "| skyhook | damper lugre |", "| sprung mass -20 % |",
            "| skyhook | randomised car |")  # fmt: skip
    for row in rows:
        assert row in table
    assert main(args) == 0  # a run without it leaves no stale table
    assert not (tmp_path / "robustness.md").exists()
