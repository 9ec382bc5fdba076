"""What ``compare`` checks of a bound file before it replays one, and what ``mr-suspension
bound`` does to keep its work: each case is a way a result went silently wrong or work was
lost before these checks."""

from __future__ import annotations

import json
import os
import shutil
import signal
from importlib import resources

import numpy as np
import pytest

from mr_suspension_env.benchmark import bound, bounds
from mr_suspension_env.benchmark.protocol import EVALUATION_SEEDS_FROM, parse_scenario
from mr_suspension_env.cli import main

DATA = resources.files("mr_suspension_env.dampers") / "data"

LENGTH = ["--episode-length", "0.5"]
TINY = ["--scenarios", "C@20", "--seeds", "2", *LENGTH, "--iterations", "3", "--no-progress"]
COMPARE = ["compare", "--scenarios", "C@20", "--seeds", "2", *LENGTH, "--controllers", "none",
           "--no-reference", "--no-shipped", "--currents", "0,0.8", "--frequencies", "0",
           "--no-progress"]  # fmt: skip
SCENARIO = parse_scenario("C@20", 0.5)


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A folder with the tiny bound of C@20 (0.5 s, 2 roads)."""
    folder = tmp_path_factory.mktemp("bound") / "b"
    assert main(["bound", *TINY, "--out", str(folder)]) == 0
    return folder


def _copy(made, tmp_path):
    folder = tmp_path / "b"
    shutil.copytree(made, folder)
    return folder, folder / bounds.file_name(SCENARIO)


def _rewrite(path, meta_change=None, command_change=None):
    meta, commands = bounds.load(path)
    if meta_change:
        meta_change(meta)
    if command_change:
        command_change(commands)
    bounds.write(path, meta, commands)


def _compare(folder, tmp_path, capsys, *extra):
    capsys.readouterr()
    code = main([*COMPARE, *extra, "--bounds", str(folder), "--out", str(tmp_path / "out")])
    return code, capsys.readouterr().err


def test_a_file_of_another_scenario_under_the_name_is_refused(made, tmp_path, capsys):
    folder, path = _copy(made, tmp_path)
    _rewrite(path, lambda meta: meta.update(scenario="D@10"))
    code, err = _compare(folder, tmp_path, capsys)
    assert code == 2 and "holds the bound of D@10 (0.5 s), not of C@20 (0.5 s)" in err


def test_a_file_of_a_longer_episode_is_refused(made, tmp_path, capsys):
    folder, _ = _copy(made, tmp_path)
    shutil.copy(folder / "C@20-0.5s.npz", folder / "C@20-0.25s.npz")
    capsys.readouterr()
    code = main([*COMPARE[:5], "--episode-length", "0.25", *COMPARE[7:], "--bounds", str(folder),
                 "--out", str(tmp_path / "out")])  # fmt: skip
    assert code == 2 and "not of C@20 (0.25 s)" in capsys.readouterr().err


@pytest.mark.parametrize("bad", [5.0, -3.0, np.inf, np.nan])
def test_commands_outside_the_coil_range_are_refused(made, tmp_path, capsys, bad):
    folder, path = _copy(made, tmp_path)
    _rewrite(path, command_change=lambda c: c["comfort"].__setitem__((1, 7), bad))
    code, err = _compare(folder, tmp_path, capsys)
    assert code == 2 and "comfort commands are not all within the coil's range 0-0.8 A" in err
    assert len(err.strip().splitlines()) == 1


def test_a_bound_of_another_engine_fails_on_its_0_A_rides(made, tmp_path, capsys):
    folder, path = _copy(made, tmp_path)

    # what a bound of an engine whose 0 A ride differs by 1e-7 would hold
    def nudged(meta):
        meta["passive"][1][0] *= 1 + 1e-7

    _rewrite(path, nudged)
    code, err = _compare(folder, tmp_path, capsys)
    assert code == 2 and "the 0 A rides of its roads differ" in err and "1e-07" in err
    assert "mr-suspension bound --scenarios C@20" in err


def test_a_bound_of_another_fingerprint_is_refused(made, tmp_path, capsys):
    folder, path = _copy(made, tmp_path)
    _rewrite(path, lambda meta: meta.update(fingerprint="0123456789ab"))
    code, err = _compare(folder, tmp_path, capsys)
    assert code == 2 and "computed on the engine of fingerprint 0123456789ab" in err
    assert "recompute it with mr-suspension bound --scenarios C@20" in err


@pytest.mark.parametrize("meta_change, message", [
    (lambda m: m.update(control_period=0), "0 < period <= length"),
    (lambda m: m.update(format=1), "its format is 1, not 2"),
    (lambda m: m.pop("passive"), "lack ['passive']"),
])  # fmt: skip
def test_damaged_settings_are_one_line_errors(made, tmp_path, capsys, meta_change, message):
    folder, path = _copy(made, tmp_path)
    _rewrite(path, meta_change)
    code, err = _compare(folder, tmp_path, capsys)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04truncated"])
def test_an_empty_or_truncated_file_is_a_one_line_error(tmp_path, capsys, content):
    folder = tmp_path / "b"
    folder.mkdir()
    (folder / bounds.file_name(SCENARIO)).write_bytes(content)
    code, err = _compare(folder, tmp_path, capsys)
    assert code == 2 and "is not a bound file of mr-suspension bound" in err
    assert "Traceback" not in err


def test_a_damper_file_is_matched_by_its_content(tmp_path, capsys, monkeypatch):
    """A bound of a parameter file applies to the file wherever it lies, not to an edited one."""
    document = json.loads((DATA / "anfis_paper.json").read_text())
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mydamper.json").write_text(json.dumps(document))
    assert main(["bound", *TINY, "--damper", "./mydamper.json", "--out", "b"]) == 0
    code, err = _compare(tmp_path / "b", tmp_path, capsys, "--damper", "mydamper.json")
    assert code == 0 and "no bound rows" not in err
    document["consequents"][0][0] *= 1.01
    (tmp_path / "mydamper.json").write_text(json.dumps(document))
    code, err = _compare(tmp_path / "b", tmp_path, capsys, "--damper", "mydamper.json")
    assert code == 0 and "no bound rows" in err and "damper='sha256:" in err


# ----------------------------------------------------------------------- mr-suspension bound
def test_an_interrupted_bound_resumed_is_the_uninterrupted_file(made, tmp_path, monkeypatch):
    calls = {"n": 0}
    optimise = bound.optimise

    def interrupted(*args, **kwargs):  # Ctrl-C in the second road's first problem
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return optimise(*args, **kwargs)

    monkeypatch.setattr(bound, "optimise", interrupted)
    folder = tmp_path / "b"
    assert main(["bound", *TINY, "--out", str(folder)]) == 130
    assert bounds.load(folder / "C@20-0.5s.npz")[0]["seeds"] == [EVALUATION_SEEDS_FROM]
    monkeypatch.setattr(bound, "optimise", optimise)
    assert main(["bound", *TINY, "--out", str(folder)]) == 0
    assert (folder / "C@20-0.5s.npz").read_bytes() == (made / "C@20-0.5s.npz").read_bytes()


def test_sigterm_keeps_the_finished_roads_and_says_how_to_continue(tmp_path, monkeypatch, capsys):
    optimise = bound.optimise
    calls = {"n": 0}

    def terminated(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            os.kill(os.getpid(), signal.SIGTERM)
        return optimise(*args, **kwargs)

    monkeypatch.setattr(bound, "optimise", terminated)
    assert main(["bound", *TINY, "--out", str(tmp_path / "b")]) == 130
    err = capsys.readouterr().err
    assert "the 1 roads finished are in" in err and "mr-suspension bound --scenarios C@20" in err
    assert bounds.load(tmp_path / "b" / "C@20-0.5s.npz")[0]["seeds"] == [EVALUATION_SEEDS_FROM]


def test_a_file_of_all_roads_in_one_problem_is_replaced_not_extended(made, tmp_path, capsys):
    """The recorded bounds before format 2 optimised all roads together; a run on more seeds
    recomputes the file rather than mix the two methods."""
    folder, path = _copy(made, tmp_path)
    _rewrite(path, lambda meta: meta.update(optimised="all roads in one problem"))
    assert main(["bound", *TINY, "--out", str(folder)]) == 0
    assert "it will be replaced" in capsys.readouterr().err
    assert path.read_bytes() == (made / "C@20-0.5s.npz").read_bytes()


def test_a_rerun_skips_the_roads_done(made, tmp_path, monkeypatch):
    folder, path = _copy(made, tmp_path)
    before = path.read_bytes()
    monkeypatch.setattr(bound, "optimise", lambda *a, **k: pytest.fail("optimised again"))
    assert main(["bound", *TINY, "--out", str(folder)]) == 0
    assert path.read_bytes() == before


@pytest.mark.parametrize("out, message", [
    ("{file}", "a file of that name exists"),
    ("/proc/x", "cannot be written there"),
    ("", "--out needs a folder name"),
    ("{damaged}", "is not a bound file of mr-suspension bound"),
    ("{blocked}", "is in the way of the bound file"),
])  # fmt: skip
def test_the_output_is_probed_before_any_road(tmp_path, capsys, monkeypatch, out, message):
    monkeypatch.setattr(bound, "optimise", lambda *a, **k: pytest.fail("started the work"))
    (tmp_path / "file").write_text("")
    (tmp_path / "damaged").mkdir()
    (tmp_path / "damaged" / "C@20-0.5s.npz").write_bytes(b"damaged")
    (tmp_path / "blocked" / "C@20-0.5s.npz").mkdir(parents=True)
    out = out.format(**{name: str(tmp_path / name) for name in ("file", "damaged", "blocked")})
    assert main(["bound", *TINY, "--out", out]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("scenarios, message", [
    ("half:C@20,full:bump@1000", "above 0 and at most 100"),
    ("", "--scenarios needs at least one ROAD@SPEED"),
    ("C@20,C@20", "--scenarios names C@20 more than once"),
])  # fmt: skip
def test_scenarios_the_bound_cannot_compute_are_refused(tmp_path, capsys, scenarios, message):
    assert main(["bound", "--scenarios", scenarios, "--out", str(tmp_path / "b")]) == 2
    assert message in capsys.readouterr().err
