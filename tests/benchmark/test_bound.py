"""The clairvoyant bound: its ride against the environment, its gradient against finite
differences of its figures, an optimised sequence replayed in the environment, the recorded
bounds in compare's tables and a tiny run of ``mr-suspension bound``."""

from __future__ import annotations

import json

import numpy as np
import pytest

import mr_suspension_env
from mr_suspension_env.benchmark import bound, bounds
from mr_suspension_env.benchmark.protocol import EVALUATION_SEEDS_FROM, parse_scenario
from mr_suspension_env.cli import main
from mr_suspension_env.controllers.evaluate import Policy, run_policies
from mr_suspension_env.envs.spec import make_config
from mr_suspension_env.fingerprint import car_fingerprint

SEEDS = [EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 1]
ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0}


def _replayed(commands: np.ndarray, **env_kwargs) -> np.ndarray:
    """The environment's (a_w, RMS deflection, RMS tyre load) of each seed under ``commands``,
    replayed by :class:`bounds.Replay` through compare's runner."""
    policy = Policy("replay", lambda env: bounds.Replay(env, commands), observation=None)
    metrics = run_policies([policy], SEEDS, **env_kwargs)[0]["replay"]
    return np.stack([metrics[f] for f in bound.FIGURES], axis=1)


@pytest.fixture(scope="module")
def short_ride() -> bound.Ride:
    return bound.Ride(make_config(**ROAD, episode_length=1.0), SEEDS)


def test_the_ride_is_the_environment_on_random_commands(short_ride):
    commands = np.random.default_rng(3).uniform(0.0, 0.8, short_ride.shape).astype(np.float32)
    got = short_ride.figures(commands.astype(float))
    np.testing.assert_allclose(got, _replayed(commands, **ROAD, episode_length=1.0), rtol=1e-6)


def test_the_gradient_is_the_finite_difference_of_the_figures(short_ride):
    commands = np.random.default_rng(4).uniform(0.0, 0.8, short_ride.shape)
    weights = np.array([[1.0, 30.0, 2.0], [0.5, 10.0, 1.0]])  # d value / d figures per road

    def value(figures):
        return float(np.sum(weights * figures)), weights

    _, grad = short_ride.value_and_gradient(commands, value)
    step = 1e-5
    for road, period in [(0, 0), (0, 37), (1, 50), (1, 99)]:
        up, down = commands.copy(), commands.copy()
        up[road, period] += step
        down[road, period] -= step
        numeric = (value(short_ride.figures(up))[0] - value(short_ride.figures(down))[0]) / (
            2 * step
        )
        # the stage derivatives are forward differences: agreement to 0.1 %, not to rounding
        assert grad[road, period] == pytest.approx(numeric, rel=1e-3, abs=1e-9)


def test_an_optimised_sequence_replays_in_the_environment_to_half_a_percent():
    config = make_config(**ROAD, episode_length=2.0)
    found = bound.optimise(config, SEEDS, "comfort", iterations=40)
    replayed = _replayed(found.commands, **ROAD, episode_length=2.0)
    np.testing.assert_allclose(found.figures, replayed, rtol=5e-3)
    # the optimum is better than 0 A's comfort and holds the other figures (to the penalty)
    change = replayed / found.passive - 1
    assert np.all(change[:, 0] < -0.01)
    assert np.all(change[:, 1:] < 1e-3)


def test_a_damper_with_internal_states_is_refused():
    with pytest.raises(ValueError, match="without internal states"):
        bound.Ride(make_config(**ROAD, episode_length=1.0, damper="lugre"), SEEDS)


def test_an_unknown_goal_is_refused():
    with pytest.raises(ValueError, match="unknown goal 'smooth'"):
        bound.objective("smooth", np.ones((1, 3)), 1.0)


def test_a_replay_past_its_steps_says_so():
    env = make_config(observation="kalman")
    replay = bounds.Replay(env, np.zeros((2, 1)))
    obs = np.zeros((2, len(replay.names)))
    replay.predict(obs)
    with pytest.raises(ValueError, match="holds 1 steps of 2 cars; asked for step 1"):
        replay.predict(obs)


def test_a_tiny_bound_run_is_read_by_compare(tmp_path, capsys):
    args = ["--scenarios", "C@20", "--seeds", "2", "--episode-length", "0.5"]
    assert main(["bound", *args, "--iterations", "5", "--out", str(tmp_path / "b")]) == 0
    scenario = parse_scenario("C@20", 0.5)
    found = bounds.find(tmp_path / "b", scenario, SEEDS[::-1], "anfis", "suv")
    assert set(found) == {"comfort", "deflection"} and found["comfort"].shape == (2, 50)
    meta, commands = bounds.load(tmp_path / "b" / bounds.file_name(scenario))
    np.testing.assert_array_equal(found["comfort"], commands["comfort"][::-1])
    assert meta["seeds"] == SEEDS and meta["damper"] == "anfis" and meta["iterations"] == 5
    # the 0 A figures it recorded are the environment's 0 A rides of its roads
    at_zero = _replayed(np.zeros((2, 50)), **ROAD, episode_length=0.5)
    np.testing.assert_array_equal(np.array(meta["passive"]), at_zero)
    # a run on other seeds of the same settings keeps these, in seed order
    other = ["--scenarios", "C@20", "--seeds", "1", "--first-seed", str(EVALUATION_SEEDS_FROM + 2)]
    other += ["--episode-length", "0.5", "--iterations", "5", "--out", str(tmp_path / "b")]
    assert main(["bound", *other]) == 0
    merged, both = bounds.load(tmp_path / "b" / bounds.file_name(scenario))
    assert merged["seeds"] == [*SEEDS, EVALUATION_SEEDS_FROM + 2]
    np.testing.assert_array_equal(both["comfort"][:2], commands["comfort"])
    # another damper, other seeds or no file: no bound, and why
    assert "damper='anfis', not 'linear'" in str(
        bounds.find(tmp_path / "b", scenario, SEEDS, "linear", "suv")
    )
    assert "lacks the seeds" in bounds.find(
        tmp_path / "b", scenario, [EVALUATION_SEEDS_FROM + 5], "anfis", "suv"
    )
    assert "no bound of B@30" in bounds.find(
        tmp_path / "b", parse_scenario("B@30", 0.5), SEEDS, "anfis", "suv"
    )
    out = tmp_path / "cmp"
    capsys.readouterr()
    assert main(["compare", *args, "--controllers", "skyhook", "--no-reference", "--no-shipped",
                 "--currents", "0,0.8", "--frequencies", "0", "--bounds", str(tmp_path / "b"),
                 "--no-progress", "--out", str(out)]) == 0  # fmt: skip
    table = (out / "results.md").read_text()
    assert "bound [clairvoyant, comfort]" in table and "a_w RMS: share of bound" in table
    # the results know what produced them
    settings = json.loads((out / "results.json").read_text())["settings"]
    assert settings["fingerprint"] == car_fingerprint("quarter")
    assert settings["env_id"] == "MRQuarterCar-v0"
    assert settings["package_version"] == mr_suspension_env.__version__
    # the whole command's wall and CPU time, its compiles and the machine's load at the start
    assert settings["wall_s"] > 0 and settings["cpu_s"] > 0 and settings["compile_s"] >= 0
    assert settings["load_average_at_start"] >= 0
    # the bound's own share of itself is whole
    row = next(line for line in table.splitlines() if "bound [clairvoyant, comfort]" in line)
    assert row.split("|")[-3].strip() == "100 %"
    # the terminal's summary fits 100 columns, the share of the bound in it
    printed = capsys.readouterr().out.splitlines()
    assert max(len(line) for line in printed) <= 100
    summary = next(line for line in printed if line.startswith("bound [clairvoyant, comfort]"))
    assert "100 %" in summary
    assert main(["compare", *args, "--controllers", "none", "--no-reference", "--no-shipped",
                 "--currents", "0,0.8", "--frequencies", "0", "--bounds", str(tmp_path),
                 "--no-progress", "--out", str(out)]) == 0  # fmt: skip
    assert "note: no bound rows: no bound of C@20 (0.5 s)" in capsys.readouterr().err
    assert "bound [clairvoyant" not in (out / "results.md").read_text()


def test_a_damaged_bound_file_is_a_one_line_error(tmp_path, capsys):
    folder = tmp_path / "b"
    folder.mkdir()
    (folder / bounds.file_name(parse_scenario("C@20", 0.5))).write_bytes(b"not an npz")
    args = ["compare", "--scenarios", "C@20", "--seeds", "2", "--episode-length", "0.5"]
    args += ["--controllers", "none", "--no-reference", "--no-shipped", "--currents", "0,0.8"]
    args += ["--frequencies", "0", "--no-progress", "--out", str(tmp_path / "out")]
    assert main([*args, "--bounds", str(folder)]) == 2
    assert "is not a bound file of mr-suspension bound" in capsys.readouterr().err


@pytest.mark.slow
def test_the_parallel_ride_is_the_serial_one():
    """The quarter car's kernel of many roads gives each car the serial kernel's samples and
    gradient, bit for bit (the bound takes it from PARALLEL_FROM roads on; the derivatives'
    array leaves the tyre load's entries of the later stages unwritten, so it is compared
    through the gradient)."""
    from mr_suspension_env.controllers.commanded import START_STATE, CommandedRide

    config = make_config(**ROAD, episode_length=1.0)
    serial, parallel = CommandedRide(config, parallel=False), CommandedRide(config)
    road_z, road_v = bound.road_stages(config, serial.offsets, SEEDS)
    commands = np.random.default_rng(6).uniform(0.0, 0.8, (len(SEEDS), config.max_steps))
    start = np.zeros((len(SEEDS), len(START_STATE)))
    (samples, jac), (expected, expected_jac) = (ride.run(commands, start, road_z, road_v)
                                                for ride in (parallel, serial))  # fmt: skip
    np.testing.assert_array_equal(samples, expected)
    weights = np.random.default_rng(7).standard_normal(samples.shape)
    np.testing.assert_array_equal(serial.gradient(jac, weights),
                                  serial.gradient(expected_jac, weights))  # fmt: skip
