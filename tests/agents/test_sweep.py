"""The sweep on Ray Tune: a two-trial sweep with tiny budgets on a local Ray, and the same
interrupted with Ctrl-C (SIGINT to the command) during its second trial and resumed, which
trains the missing trial only (both slow, ``-m slow``: Ray's start-up alone would take the
default run past its five minutes); bad sweeps refused before Ray starts; the aggregate's
statistics against rliable's definitions."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("ray")
pytest.importorskip("rliable")

from mr_suspension_env.agents.checkpoints import has_model
from mr_suspension_env.benchmark.aggregate import group_name, trial_folder

TINY = """\
MRQuarterCar-v0:
  n_timesteps: 64
  policy: MlpPolicy
  n_envs: 2
  n_steps: 32
  batch_size: 32
  n_epochs: 2
  policy_kwargs: "dict(net_arch=[8])"
  normalize: true
"""
COMMAND = [sys.executable, "-c", "import sys; from mr_suspension_env.cli import main; "
           "sys.exit(main())"]  # fmt: skip


def _wait_for(condition, process: subprocess.Popen, timeout: float) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if process.poll() is not None:
            raise AssertionError(f"the sweep ended (code {process.returncode}) before it was due")
        if time.monotonic() > end:
            process.kill()
            raise AssertionError("the sweep took too long")
        time.sleep(0.2)


def _trained(run: Path) -> bool:
    """Whether a trial's training ended (train records the steps trained after its files)."""
    config = run / "config.yaml"
    return config.is_file() and "timesteps_trained" in yaml.safe_load(config.read_text())


def _tiny_sweep(tmp_path: Path, grid: str) -> tuple[Path, list[str]]:
    """A sweep folder and the arguments of a two-trial sweep of tiny budgets (``grid``: the
    two trials' n_timesteps), one trial at a time on one CPU."""
    hyperparams = tmp_path / "tiny.yml"
    hyperparams.write_text(TINY)
    sweep = tmp_path / "sweep"
    args = ["sweep", "--out", str(sweep), "--seeds", "1", "--variants", "exact",
            "--grid", f"n_timesteps={grid}", "--hyperparams", str(hyperparams),
            "--env-kwargs", '{"episode_length": 0.3}', "--eval-freq", "256", "--eval-cars", "2",
            "--checkpoint-freq", "64", "--scenario", "C@20", "--scenarios", "C@20",
            "--benchmark-seeds", "2", "--episode-length", "0.5", "--cpus", "1",
            "--max-concurrent", "1"]  # fmt: skip
    return sweep, args


@pytest.mark.slow  # Ray's start-up and its trial processes: about 40 s
def test_a_two_trial_sweep_runs_on_a_local_ray(tmp_path, capsys):
    """Two trials in one sweep on a local Ray, in this process: each a run folder with its
    validation evaluations and its benchmark result in Ray Tune's records; then (without Ray)
    the compare of both with the aggregate over their seeds."""
    from mr_suspension_env.cli import main

    sweep, args = _tiny_sweep(tmp_path, "256,512")
    assert main([*args, "--controllers", "none", "--no-compare"]) == 0
    assert not (sweep / "benchmark").exists()
    assert main(["sweep", "--out", str(sweep), "--aggregate-only"]) == 0
    runs = [trial_folder(sweep, "exact", "ppo", 0, f"n_timesteps={n}") for n in (256, 512)]
    for run, steps in zip(runs, (256, 512), strict=True):
        assert yaml.safe_load((run / "config.yaml").read_text())["timesteps_trained"] >= steps
        assert (run / "evaluations.csv").read_text().count("\n") >= 2  # header and a row
    finished = 0
    for result in (sweep / "tune").glob("trial_*/result.json"):
        rows = [json.loads(line) for line in result.read_text().splitlines() if line.strip()]
        assert rows[0]["phase"] == "validation"  # reported as it trained
        finished += rows[-1]["phase"] == "benchmark"
    assert finished == 2
    summary = json.loads((sweep / "benchmark" / "aggregate.json").read_text())
    assert set(summary["groups"]) == {group_name(run) for run in runs}
    assert summary["reference"] is None  # --controllers none: no controller to beat
    assert "a_w" in capsys.readouterr().err  # each trial's benchmark figure


@pytest.mark.slow  # two sweeps' Ray start-ups and a resumed training: about 80 s
def test_an_interrupted_sweep_resumes_only_its_missing_trial(tmp_path):
    # two trials run one after the other: 64 steps, then 6,000 steps (interrupted)
    sweep, args = _tiny_sweep(tmp_path, "64,6000")
    args += ["--controllers", "skyhook"]
    first = trial_folder(sweep, "exact", "ppo", 0, "n_timesteps=64")
    second = trial_folder(sweep, "exact", "ppo", 0, "n_timesteps=6000")
    env = {**os.environ, "RAY_DEDUP_LOGS": "0"}
    process = subprocess.Popen([*COMMAND, *args], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)  # fmt: skip
    # interrupted once the first has trained and the second has a checkpoint to continue from
    _wait_for(lambda: _trained(first) and has_model(second), process, timeout=240)
    process.send_signal(signal.SIGINT)  # Ctrl-C: Ray Tune saves the experiment and returns
    output, _ = process.communicate(timeout=120)
    assert process.returncode == 130, output
    assert "interrupted: finish it with" in output
    assert _trained(first) and not _trained(second)
    trained_first = (first / "model.zip").stat().st_mtime_ns

    resumed = subprocess.run([*COMMAND, "sweep", "--out", str(sweep), "--resume"], env=env,
                             capture_output=True, text=True, timeout=400)  # fmt: skip
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert (first / "model.zip").stat().st_mtime_ns == trained_first  # not trained again
    config = yaml.safe_load((second / "config.yaml").read_text())
    assert config["timesteps_trained"] >= 6000
    assert config["resumes"][0]["from_steps"] > 0  # continued from its checkpoint
    evaluations = (second / "evaluations.csv").read_text().splitlines()
    assert len(evaluations) > 1  # validated during training
    summary = json.loads((sweep / "benchmark" / "aggregate.json").read_text())
    assert set(summary["groups"]) == {group_name(first), group_name(second), "skyhook"}
    assert (sweep / "benchmark" / "aggregate_profiles.png").stat().st_size > 0


def test_the_aggregate_follows_rliables_definitions():
    """IQM and mean of a group against numpy (the middle half of the sorted scores), the
    probability of improvement against a direct count of the pairs, on a Result with a known
    score matrix."""
    from mr_suspension_env.benchmark.aggregate import aggregate
    from mr_suspension_env.benchmark.protocol import parse_scenario
    from mr_suspension_env.benchmark.results import Result
    from mr_suspension_env.controllers.evaluate import Policy

    rng = np.random.default_rng(3)
    scenarios = [parse_scenario("C@20"), parse_scenario("B@30")]
    names = [f"agent:{k}" for k in range(8)]
    base = np.full(4, 1.0)
    metrics = {}
    gains = rng.uniform(-2.0, 4.0, size=(8, 2))  # the comfort gains [%], runs x tasks
    for t, scenario in enumerate(scenarios):
        table = {"0.0 A": {"weighted_rms": base}}
        for name, gain in zip(names, gains[:, t], strict=True):
            table[name] = {"weighted_rms": base * (1 - gain / 100)}
        table["skyhook"] = {"weighted_rms": base * (1 - 1.0 / 100)}  # a gain of 1 %
        metrics[scenario.name] = table
    policies = [Policy("0.0 A", None, kind="passive"), Policy("skyhook", None)]
    policies += [Policy(name, None, kind="agent") for name in names]
    result = Result(scenarios, policies, list(range(4)), metrics)
    summary = aggregate(result, {"ppo": names})
    entry = summary["groups"]["ppo"]
    flat = np.sort(gains.ravel())
    assert entry["iqm"][0] == pytest.approx(flat[4:12].mean(), rel=1e-6)  # 16 scores: 4..11
    assert entry["mean"][0] == pytest.approx(gains.mean(), rel=1e-6)
    assert entry["iqm"][1] <= entry["iqm"][0] <= entry["iqm"][2]
    assert summary["reference"] == "skyhook"
    beaten = np.mean(gains > 1.0, axis=0).mean()  # P(X > Y) per task, averaged over tasks
    assert entry["probability_of_improvement"][0] == pytest.approx(beaten, abs=1e-6)
    # one run: no bootstrap, the interval is the point
    one = aggregate(result, {"one": names[:1]})["groups"]["one"]
    assert one["iqm"] == [pytest.approx(gains[0].mean())] * 3
    assert one["probability_of_improvement"] == [pytest.approx(np.mean(gains[0] > 1.0))] * 3


@pytest.mark.parametrize(
    "args, message",
    [
        (["--variants", "exact,noisy"], "unknown variant"),
        (["--algos", "ppo,dqn"], "unknown algorithm"),
        (["--scenarios", "Z@20"], "Z@20"),
        (["--env-kwargs", '{"speed": -1}'], "speed"),
        (["--resume"], "not a sweep folder"),
        (["--timesteps", "100"], "less than one rollout of ppo"),
    ],
)
def test_a_bad_sweep_is_refused_before_ray_starts(args, message, tmp_path, capsys):
    from mr_suspension_env.cli import main

    assert main(["sweep", "--out", str(tmp_path / "s"), *args]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_compare_refuses_a_folder_that_is_not_a_sweep(tmp_path, capsys):
    from mr_suspension_env.cli import main

    assert main(["compare", "--agents-from", str(tmp_path), "--no-shipped", "--quick"]) == 2
    assert "holds no trials of mr-suspension sweep" in capsys.readouterr().err
