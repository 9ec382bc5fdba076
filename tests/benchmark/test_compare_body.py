"""compare on the half and full car: the scenarios, the policies, the pairing, a tiny run."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from mr_suspension_env.benchmark.protocol import (
    EVALUATION_SEEDS_FROM,
    body_controller_policies,
    parse_scenario,
    passive_policies,
)
from mr_suspension_env.benchmark.runner import ride
from mr_suspension_env.cli import main
from mr_suspension_env.controllers import Constant, PerCorner

SEEDS = [EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 1]


def test_body_scenarios_parse_round_trip_and_refuse():
    for text in ("half:C@20", "full:C@20", "full:bump-left@10", "full:pothole-right@12"):
        scenario = parse_scenario(text)
        assert scenario.name == text and parse_scenario(scenario.name) == scenario
    assert parse_scenario("full:bump-left@10").env_kwargs()["tracks"] == "left"
    assert parse_scenario("C@20").car == "quarter"
    for bad, words in (("truck:C@20", "unknown vehicle"), ("half:bump-left@10", "full car"),
                       ("full:bump-up@10", "bump-left"), ("C@20-left", "ROAD@SPEED")):  # fmt: skip
        with pytest.raises(ValueError, match=words):
            parse_scenario(bad)


def test_a_ride_is_paired_and_equals_single_environments():
    """The frontier's cars and a controller's ride the same roads as single environments of
    the same seeds (the vector run's metrics are the single runs')."""
    scenario = parse_scenario("full:C@20", 0.5)
    policies = [*passive_policies([0.0], "full"), *body_controller_policies(["add"], False)]
    metrics, _ = ride(scenario, policies, SEEDS)
    for i, seed in enumerate(SEEDS):
        env = gym.make("MRFullCar-v0", observation="sensors", **scenario.env_kwargs())
        obs, _ = env.reset(seed=seed)
        law = PerCorner(env, Constant, current=0.0)
        done = False
        while not done:
            obs, _, _, done, info = env.step(law.predict(obs)[0])
        single = info["episode_metrics"]
        for name in ("weighted_rms", "vibration_total_value", "deflection_rms"):
            assert metrics["0.0 A"][name][i] == pytest.approx(single[name], rel=1e-12)
    assert not np.allclose(metrics["add"]["weighted_rms"], metrics["0.0 A"]["weighted_rms"])


def test_a_full_car_compare_with_preview_rides_the_roads_of_one_without(tmp_path):
    """--preview adds the preview MPC and changes nothing else: the passive and the MPC
    without preview ride the same roads, to the last bit, with and without the sensor."""
    runs = {}
    for preview in ([], ["--preview"]):
        out = tmp_path / ("preview" if preview else "plain")
        controllers = "mpc,mpc-preview" if preview else "mpc"
        assert main(["compare", "--no-progress", "--scenarios", "full:C@20", "--seeds", "2",
                     "--episode-length", "0.3", "--currents", "0,0.8", "--controllers",
                     controllers, "--no-reference", *preview, "--out", str(out)]) == 0  # fmt: skip
        runs[bool(preview)] = json.loads((out / "results.json").read_text())
    names = [p["name"] for p in runs[True]["policies"]]
    assert names == ["0.0 A", "0.8 A", "mpc", "mpc-preview"]
    assert runs[True]["settings"]["preview"] and not runs[False]["settings"]["preview"]
    plain, seen = runs[False]["per_seed"]["full:C@20"], runs[True]["per_seed"]["full:C@20"]
    for name in ("0.0 A", "0.8 A", "mpc"):
        assert plain[name] == seen[name], name
    assert seen["mpc-preview"]["weighted_rms"] != seen["mpc"]["weighted_rms"]


def test_a_tiny_half_car_compare_writes_its_tables(tmp_path, capsys):
    run = ["compare", "--no-progress", "--scenarios", "half:C@20", "--seeds", "2",
           "--episode-length", "0.5", "--currents", "0,0.8", "--controllers", "add",
           "--out", str(tmp_path)]  # fmt: skip
    assert main(run) == 0
    result = json.loads((tmp_path / "results.json").read_text())
    names = [p["name"] for p in result["policies"]]
    assert names == ["0.0 A", "0.8 A", "add", "lqr [privileged]"]
    metrics = {row["metric"] for row in result["rows"]}
    assert {"vibration_total_value", "pitch_weighted_rms"} <= metrics
    assert "roll_weighted_rms" not in metrics  # the half car has no roll
    assert result["settings"]["car"] == "half"
    assert "half car" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "words"), [
    (["--scenarios", "C@20,full:C@20"], "one vehicle"),
    (["--scenarios", "full:C@20", "--robustness"], "quarter car only"),
    (["--scenarios", "full:C@20", "--agents-from", "x"], "quarter car only"),
    (["--scenarios", "full:C@20", "--vehicle", "compact"], "SUV"),
    (["--scenarios", "full:C@20", "--controllers", "lqr-clipped"], "unknown controller"),
    (["--scenarios", "full:C@20", "--controllers", "mpc-preview"], "--preview"),
])  # fmt: skip
def test_body_compare_refuses_what_it_cannot_run(args, words, capsys):
    assert main(["compare", "--no-progress", *args]) == 2
    assert words in capsys.readouterr().err
