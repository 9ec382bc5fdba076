"""The benchmark: frontier gains against hand-worked numbers, paired statistics against scipy,
the pairing itself (same seed, same road and noise), the sine bank and the bump metrics
against the single environment, and a tiny end-to-end run of ``mr-suspension compare``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import mr_suspension_env
from mr_suspension_env.benchmark.protocol import (
    BODY_METRICS,
    BUMP_METRICS,
    EVALUATION_SEEDS_FROM,
    METRICS,
    controller_policies,
    parse_scenario,
    passive_policies,
)
from mr_suspension_env.benchmark.report import HEADLINE
from mr_suspension_env.benchmark.runner import compare as run_compare
from mr_suspension_env.benchmark.runner import ride, transmissibility
from mr_suspension_env.benchmark.stats import frontier_gains, interval, paired_change
from mr_suspension_env.cli import main
from mr_suspension_env.controllers.evaluate import Policy
from mr_suspension_env.envs.quarter_car import MRQuarterCarEnv
from mr_suspension_env.frequency import sine_response
from mr_suspension_env.metrics import FIGURES

SEEDS = [EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 1]


def test_frontier_gains_against_hand_worked_numbers():
    passive = [(1.0, 10.0, 20.0), (2.0, 6.0, 18.0)]  # (comfort, deflection, tyre load)
    gains = frontier_gains(passive, (1.5, 7.0, 18.0))
    # D_f(1.5) = 8, T_f(1.5) = 19; C_f(7) = 2 - (7 - 6) / (10 - 6) * (2 - 1) = 1.75
    assert gains["deflection_gain"] == pytest.approx(1 - 7 / 8)
    assert gains["tyre_load_gain"] == pytest.approx(1 - 18 / 19)
    assert gains["comfort_gain"] == pytest.approx(1 - 1.5 / 1.75)
    assert gains["outside"] == []
    # better comfort than every passive point: compared with the nearest end, and said so
    beyond = frontier_gains(passive, (0.9, 9.0, 20.0))
    assert beyond["deflection_gain"] == pytest.approx(1 - 9 / 10)
    assert beyond["outside"] == ["comfort"]


def test_a_constant_current_has_frontier_gain_zero():
    passive = [(1.0, 10.0, 20.0), (1.3, 8.0, 17.0), (2.0, 6.0, 18.0)]
    for point in passive:
        gains = frontier_gains(passive, point)
        for key in ("deflection_gain", "tyre_load_gain", "comfort_gain"):
            assert gains[key] == pytest.approx(0.0, abs=1e-12)


def test_interval_is_student_t_of_scipy():
    x = np.array([1.0, 1.4, 0.7, 1.9, 1.1])
    mean, half = interval(x)
    lo, hi = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
    assert mean == pytest.approx(x.mean())
    assert half == pytest.approx((hi - lo) / 2)


def test_scenarios_parse_and_refuse():
    assert parse_scenario("c@20").name == "C@20"
    assert parse_scenario("bump@10").episode_length == 4.0
    for bad, words in (("C", "ROAD@SPEED"), ("C@fast", "ROAD@SPEED"), ("Z@10", "unknown road")):
        with pytest.raises(ValueError, match=words):
            parse_scenario(bad)


@pytest.fixture(scope="module")
def twin_run():
    """Skyhook twice and two constants on the same seeds of a short class C ride."""
    policies = passive_policies([0.0, 0.8]) + controller_policies(["skyhook"], False)
    twin = Policy("skyhook again", policies[-1].make)
    scenario = parse_scenario("C@20", 1.0)
    metrics, _ = ride(scenario, [*policies, twin], SEEDS)
    return metrics


def test_same_seed_same_road_and_noise_so_the_paired_change_against_itself_is_zero(twin_run):
    for metric in FIGURES:
        change, half = paired_change(twin_run["skyhook again"][metric], twin_run["skyhook"][metric])
        assert change == 0.0 and (half == 0.0 or np.isnan(half))
    # and different seeds are different roads
    assert twin_run["0.0 A"]["weighted_rms"][0] != twin_run["0.0 A"]["weighted_rms"][1]


def test_the_vector_run_equals_single_environments_on_the_same_seed(twin_run):
    for current, name in ((0.0, "0.0 A"), (0.8, "0.8 A")):
        env = MRQuarterCarEnv(episode_length=1.0, action_mode="physical")
        env.reset(seed=SEEDS[1])
        while True:
            *_, truncated, info = env.step(np.array([current], dtype=np.float32))
            if truncated:
                break
        assert twin_run[name]["weighted_rms"][1] == pytest.approx(
            info["episode_metrics"]["weighted_rms"], rel=1e-9
        )


def test_sine_bank_transmissibility_equals_the_single_env_sine_response():
    frequencies = [1.2, 6.0]
    policies = passive_policies([0.0, 0.8])
    gains = transmissibility(policies, frequencies, amplitude=0.002)
    for current, name in ((0.0, "0.0 A"), (0.8, "0.8 A")):
        single = np.abs(sine_response(frequencies, current, amplitude=0.002))
        np.testing.assert_allclose(gains[name], single, rtol=0.01)


def test_bump_peak_and_settling_against_a_single_environment():
    scenario = parse_scenario("bump@10")
    metrics, (_, series) = ride(scenario, passive_policies([0.0]), SEEDS[:1])
    env = MRQuarterCarEnv(road="bump", speed=10.0, episode_length=4.0, action_mode="physical")
    env.reset(seed=SEEDS[0])
    accel = []
    while True:
        *_, truncated, info = env.step(np.array([0.0], dtype=np.float32))
        accel.append(info["body_acceleration"])
        if truncated:
            break
    accel = np.abs(accel)
    peak = accel.max()
    # the wheel reaches the bump (5 m ahead) at 0.5 s; settled once |a_s| stays within 5 %
    last = 0.01 * (1 + np.flatnonzero(accel > 0.05 * peak)[-1])
    assert metrics["0.0 A"]["peak_body_acceleration"][0] == pytest.approx(peak)
    assert metrics["0.0 A"]["settling_time"][0] == pytest.approx(last - 0.5)
    np.testing.assert_allclose(np.abs(series["0.0 A"]), accel)


#: A tiny compare: two scenarios, two roads, 0.5 s episodes, two controllers.
TINY = [
    "compare",
    "--scenarios",
    "C@20,bump@10",
    "--seeds",
    "2",
    "--episode-length",
    "0.5",
    "--controllers",
    "skyhook,add",
    "--currents",
    "0,0.8",
    "--frequencies",
    "2",
    "--no-progress",
    "--no-shipped",
]
#: What a compare without agents must not import (the rl extra's packages and our users of
#: them). PyYAML is not among them: numba imports it where it is installed.
HEAVY = (
    "torch",
    "stable_baselines3",
    "mr_suspension_env.agents.train",
    "mr_suspension_env.agents.policy",
    "mr_suspension_env.agents.config",
)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    """The tiny compare's output folder, run once for the tests of this module."""
    out = tmp_path_factory.mktemp("tiny")
    assert main([*TINY, "--out", str(out)]) == 0
    return out


def test_a_tiny_compare_writes_tables_and_figures(tiny):
    for name in (
        "results.csv",
        "results.md",
        "results.json",
        *(
            f"{figure}.{kind}"
            for figure in ("frontier", "bars", "transmissibility", "bump")
            for kind in ("png", "pdf")
        ),
    ):
        assert (tiny / name).stat().st_size > 0
    first = json.loads((tiny / "results.json").read_text())
    assert first["seeds"] == SEEDS
    names = [p["name"] for p in first["policies"]]
    assert names == ["0.0 A", "0.8 A", "skyhook", "add", "lqr [privileged]"]
    gains = first["frontier_gains"]
    assert gains["0.8 A"]["deflection_gain"] == pytest.approx(0.0, abs=1e-12)


def test_compare_without_agents_imports_no_rl_package_and_repeats_itself(tiny, tmp_path):
    """The same tiny compare in a fresh interpreter: the same rows (deterministic across
    processes), and neither torch nor Stable-Baselines3 nor the agents' training imported."""
    script = (
        "import sys\n"
        "from mr_suspension_env.cli import main\n"
        f"code = main({[*TINY, '--out', str(tmp_path)]!r})\n"
        f"print('imported:', [m for m in {HEAVY!r} if m in sys.modules])\n"
        "raise SystemExit(code)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "imported: []" in done.stdout
    assert "Beyond passive" in done.stdout and "skyhook" in done.stdout
    first = json.loads((tiny / "results.json").read_text())
    second = json.loads((tmp_path / "results.json").read_text())
    assert first["rows"] == second["rows"]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--scenarios", "Q@10"], "unknown road"),
        (["--controllers", "skyhok"], "unknown controller"),
        (["--damper", "nonsense"], "damper"),
    ],
)
def test_compare_refuses_bad_options_before_running(args, words, capsys):
    assert main(["compare", "--no-progress", *args]) == 2
    assert words in capsys.readouterr().err


def test_compare_refuses_tuning_seeds(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--first-seed", "5"])
    assert "1000000" in capsys.readouterr().err


def test_the_tables_show_episode_figures() -> None:
    """Every metric a table shows is an episode figure of the metrics, or one of the bump's,
    or one of the half and full car's."""
    assert set(METRICS) <= set(FIGURES)
    assert {h[0] for h in HEADLINE} <= set(METRICS) | set(BUMP_METRICS) | set(BODY_METRICS)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--scenarios", "bump@0.01"], "at least 1.83 m/s"),
        (["--scenarios", "C@20", "--episode-length", "0.001"], "control_period <= episode_length"),
        (["--out", ""], "--out needs a folder"),
        (["--out", "{file}"], "a file of that name exists"),
        (["--out", "{file}/sub"], "cannot be written there"),
        (["--out", "/proc/results"], "cannot be written there"),
        (
            ["--preview", "--damper", "lugre", "--controllers", "nmpc-preview"],
            "without internal states; --damper lugre has 1 internal",
        ),
    ],
)
def test_compare_checks_its_options_before_any_simulation(args, words, tmp_path, capsys,
                                                         monkeypatch):  # fmt: skip
    """The checks run before the runner: a runner that fails when called is never reached."""
    import mr_suspension_env.benchmark.cli as cli

    def no_run(*args, **kwargs):
        raise AssertionError("the simulation started")

    monkeypatch.setattr(cli, "run_compare", no_run)
    file = tmp_path / "taken"
    file.write_text("")
    args = [a.format(file=file) for a in args]
    assert main(["compare", "--no-progress", "--no-shipped", *args]) == 2
    assert words in capsys.readouterr().err


def test_with_a_lugre_damper_the_preview_comparison_leaves_the_nmpc_out(tmp_path, capsys):
    args = ["compare", "--no-progress", "--no-shipped", "--preview", "--damper", "lugre",
            "--scenarios", "C@20", "--seeds", "2", "--episode-length", "0.1", "--currents", "0,0.8",
            "--frequencies", "0", "--no-bound", "--no-reference",
            "--out", str(tmp_path)]  # fmt: skip
    assert main(args) == 0
    assert "nmpc-preview, nmpc left out" in capsys.readouterr().err
    names = [p["name"] for p in json.loads((tmp_path / "results.json").read_text())["policies"]]
    assert "mpc-preview" in names and not any(name.startswith("nmpc") for name in names)


def test_quick_is_a_preset_that_explicit_options_override(tmp_path):
    run = ["compare", "--quick", "--scenarios", "C@20", "--controllers", "none", "--currents",
           "0,0.8", "--no-reference", "--no-shipped", "--no-progress"]  # fmt: skip
    assert main([*run, "--seeds", "2", "--episode-length", "0.5", "--out", str(tmp_path)]) == 0
    recorded = json.loads((tmp_path / "results.json").read_text())
    assert recorded["seeds"] == SEEDS
    assert recorded["settings"]["episode_length_s"] == 0.5
    assert recorded["frequencies"] == []


def test_the_command_alone_lists_its_commands(capsys):
    assert main([]) == 2
    listed = capsys.readouterr().err
    assert all(command in listed for command in ("compare", "train", "fit-anfis"))


def _small_result(frequencies: list[float]):
    """A result of two constant currents on two short roads (and sine runs at
    ``frequencies``)."""
    scenarios = [parse_scenario("C@20", 0.3), parse_scenario("bump@10")]
    return run_compare(scenarios, passive_policies([0.0, 0.8]), SEEDS, frequencies)


def test_a_folder_holds_the_files_of_one_run(tmp_path):
    """Two writers into one folder at once leave one run's complete set of files; a later run
    with fewer figures leaves none of the earlier run's behind; other files stay."""
    import threading

    from mr_suspension_env.benchmark import report

    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with_sines, without = _small_result([2.0]), _small_result([])
    writers = [threading.Thread(target=report.write, args=(r, out)) for r in (with_sines, without)]
    for writer in writers:
        writer.start()
    for writer in writers:
        writer.join()
    names = {p.name for p in out.iterdir()}
    every = {*report.RESULT_FILES, "notes.txt"}
    sines = {"transmissibility.png", "transmissibility.pdf"}
    assert names in (every, every - sines)
    recorded = json.loads((out / "results.json").read_text())
    assert bool(recorded["frequencies"]) == ("transmissibility.png" in names)
    report.write(without, out)
    assert {p.name for p in out.iterdir()} == every - sines
    assert (out / "notes.txt").read_text() == "mine"


def test_compare_takes_a_damper_parameter_file(tmp_path):
    """What fit-anfis writes can be benchmarked from the command line."""
    data = Path(mr_suspension_env.__file__).parent / "dampers" / "data" / "anfis_paper.json"
    tiny = ["compare", "--scenarios", "C@20", "--seeds", "2", "--episode-length", "0.3",
            "--controllers", "skyhook", "--currents", "0,0.8", "--frequencies", "0",
            "--no-reference", "--no-shipped", "--no-progress"]  # fmt: skip
    assert main([*tiny, "--damper", str(data), "--out", str(tmp_path / "file")]) == 0
    assert main([*tiny, "--out", str(tmp_path / "name")]) == 0
    by_file = json.loads((tmp_path / "file" / "results.json").read_text())["rows"]
    by_name = json.loads((tmp_path / "name" / "results.json").read_text())["rows"]
    assert by_file == by_name  # the packaged file is the paper's network


def test_a_compare_with_preview_adds_the_nmpc_rows_and_rides_the_same_roads(tmp_path):
    """--preview with the NMPC: its three rows, the privileged one with the exact road of its
    own (recorded with the policy), and nothing else changed: the passive rows ride the same
    roads as in a run without the sensor, and the privileged NMPC's sensor changes neither."""
    runs = {}
    for preview in ([], ["--preview"]):
        out = tmp_path / ("preview" if preview else "plain")
        chosen = "lqr,nmpc-preview,nmpc" if preview else "lqr"
        run = ["compare", "--no-progress", "--scenarios", "C@20", "--seeds", "2",
               "--episode-length", "0.5", "--currents", "0,0.8", "--frequencies", "0",
               "--controllers", chosen, "--no-bound", "--no-shipped", *preview,
               "--out", str(out)]  # fmt: skip
        assert main(run) == 0
        runs[bool(preview)] = json.loads((out / "results.json").read_text())
    policies = {p["name"]: p for p in runs[True]["policies"]}
    assert list(policies) == ["0.0 A", "0.8 A", "lqr", "nmpc-preview", "nmpc",
                              "nmpc-preview [privileged]", "lqr [privileged]"]  # fmt: skip
    privileged = policies["nmpc-preview [privileged]"]
    assert privileged["observation"] == "privileged" and privileged["kind"] == "reference"
    assert privileged["environment"]["preview"]["noise"] == 0.0
    assert privileged["environment"]["preview"]["points"] == 401  # every stage of 0.4 s
    assert "environment" not in policies["nmpc-preview"]
    plain, seen = runs[False]["per_seed"]["C@20"], runs[True]["per_seed"]["C@20"]
    for name in ("0.0 A", "0.8 A", "lqr", "lqr [privileged]"):
        assert plain[name] == seen[name], name
    assert seen["nmpc-preview"]["weighted_rms"] != seen["nmpc"]["weighted_rms"]  # both ran


def test_the_frontier_holds_every_point_it_draws_and_the_figures_come_in_two_formats(tmp_path):
    """The top row of the frontier shows the whole passive frontier and every policy with its
    interval; the bottom row zooms on the policies; each figure is a PNG and a PDF."""
    from mr_suspension_env.benchmark import figures

    scenarios = [parse_scenario("C@20", 0.3), parse_scenario("bump@10")]
    policies = passive_policies([0.0, 0.4, 0.8]) + controller_policies(["skyhook", "add"])
    result = run_compare(scenarios, policies, SEEDS, [])
    fig = figures.frontier_figure(result)
    for ax in fig.axes[:2]:  # the top row
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        for line in ax.get_lines():  # the frontier, the markers and the interval caps
            xs, ys = line.get_xdata(), line.get_ydata()
            assert np.all((x0 <= xs) & (xs <= x1)) and np.all((y0 <= ys) & (ys <= y1))
    paths = figures.draw_all(result, tmp_path)
    assert set(paths) == {f"{n}{k}" for n in ("bars", "frontier", "bump") for k in ("", "-pdf")}
    assert all(path.stat().st_size > 1000 for path in paths.values())
    assert (tmp_path / "frontier.pdf").read_bytes()[:5] == b"%PDF-"
