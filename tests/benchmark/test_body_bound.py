"""The half and full car's clairvoyant bound: its figures against the environment replaying the
same commands, its gradient against finite differences, an optimisation that holds what it
must, a tiny ``mr-suspension bound`` read by compare, and the roads as Ray tasks."""

from __future__ import annotations

import numpy as np
import pytest

from mr_suspension_env.benchmark import bound, bound_cli, bounds
from mr_suspension_env.benchmark.protocol import EVALUATION_SEEDS_FROM, parse_scenario
from mr_suspension_env.cli import main
from mr_suspension_env.controllers.evaluate import run_policies
from mr_suspension_env.envs.body_spec import make_body_config

SEEDS = [EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + 1]
ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0}
#: The figures compare's runner gives a body car (the per-corner ones are the bound's own).
SHARED = ("weighted_rms", "deflection_rms", "dynamic_tyre_load_rms", "pitch_weighted_rms",
          "roll_weighted_rms")  # fmt: skip
TINY = ["--seeds", "2", "--episode-length", "0.5", "--iterations", "3", "--no-progress"]


@pytest.fixture(scope="module", params=["half", "full"])
def short_ride(request) -> bound.BodyRide:
    return bound.BodyRide(make_body_config(request.param, **ROAD, episode_length=1.0), SEEDS)


def test_the_figures_are_the_environment_replaying_the_commands(short_ride):
    commands = np.random.default_rng(3).uniform(0.0, 0.8, short_ride.shape).astype(np.float32)
    got = short_ride.figures(commands.astype(float))
    car = "full" if short_ride.corners == 4 else "half"
    scenario = parse_scenario(f"{car}:C@20", 1.0)
    policy = bounds.replay_policy("replay", scenario, commands)
    metrics = run_policies([policy], SEEDS, car=car, **scenario.env_kwargs())[0]["replay"]
    # the replay's commands pass through the float32 normalised actions: 1e-7 of a command
    for k, name in enumerate(short_ride.names[: len(SHARED) - (car == "half")]):
        np.testing.assert_allclose(got[:, k], metrics[name], rtol=1e-6, err_msg=name)


@pytest.mark.parametrize("goal", bound.GOALS)
def test_the_gradient_is_the_finite_difference_of_the_penalised_problem(short_ride, goal):
    commands = np.random.default_rng(4).uniform(0.0, 0.8, short_ride.shape)
    passive = short_ride.figures(np.zeros(short_ride.shape))
    problem = bound.objective(goal, passive, 1e2, short_ride.held(goal), short_ride.names)
    _, grad = short_ride.value_and_gradient(commands, problem)
    step = 1e-5
    for index in [(0, 0, 0), (0, 37, 1), (1, 50, short_ride.corners - 1), (1, 99, 0)]:
        up, down = commands.copy(), commands.copy()
        up[index] += step
        down[index] -= step
        numeric = (problem(short_ride.figures(up))[0] - problem(short_ride.figures(down))[0]) / (
            2 * step
        )
        assert grad[index] == pytest.approx(numeric, rel=2e-3, abs=1e-7)


def test_the_comfort_bound_holds_every_corner_and_the_rotations():
    config = make_body_config("full", **ROAD, episode_length=2.0)
    found = bound.optimise(config, SEEDS[:1], "comfort", iterations=60)
    change = dict(zip(found.names, 100 * found.change()[0], strict=True))
    assert change["weighted_rms"] < -5.0
    held = [name for name, kept in zip(found.names, bound.BodyRide(config, SEEDS[:1])
                                       .held("comfort"), strict=True) if kept]  # fmt: skip
    assert len(held) == 10  # pitch, roll, four deflections, four tyre loads
    assert all(change[name] < 0.5 for name in held), change  # the penalty's slack
    assert found.commands.shape == (1, config.max_steps, 4)


def test_a_tiny_body_bound_is_replayed_in_compare(tmp_path, capsys):
    folder = tmp_path / "b"
    assert main(["bound", "--scenarios", "full:C@20", *TINY, "--out", str(folder)]) == 0
    meta, commands = bounds.load(folder / "full:C@20-0.5s.npz")
    assert commands["comfort"].shape == (2, 50, 4)
    assert meta["fingerprint"] != bounds.settings(parse_scenario("C@20", 0.5), "anfis", "suv",
                                                  3)["fingerprint"]  # the full car's  # fmt: skip
    out = tmp_path / "cmp"
    assert main(["compare", "--scenarios", "full:C@20", "--seeds", "2", "--episode-length", "0.5",
                 "--controllers", "none", "--no-reference", "--no-shipped", "--currents", "0,0.8",
                 "--no-progress", "--bounds", str(folder), "--out", str(out)]) == 0  # fmt: skip
    table = (out / "results.md").read_text()
    assert "bound [clairvoyant, comfort]" in table and "share of bound" in table
    recorded = np.mean(meta["goals"]["comfort"]["change_pct"]["weighted_rms"])
    assert recorded < 0


@pytest.mark.parametrize("options, message", [
    (["--vehicle", "compact"], "the half and full car are the SUV's"),
    (["--cpus", "2"], "--cpus is the local Ray's"),
    (["--address", "auto", "--cpus", "2"], "--cpus is the local Ray's"),
])  # fmt: skip
def test_options_a_body_bound_cannot_take_are_refused(tmp_path, capsys, options, message):
    code = main(["bound", "--scenarios", "half:C@20", *options, *TINY,
                 "--out", str(tmp_path / "b")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_a_replay_of_commands_of_another_car_says_so():
    env_commands = np.zeros((2, 50))  # a quarter car's: one damper
    scenario = parse_scenario("full:C@20", 0.5)
    policy = bounds.replay_policy("replay", scenario, env_commands)
    with pytest.raises(ValueError, match="commands of shape"):
        run_policies([policy], SEEDS, car="full", **scenario.env_kwargs())


@pytest.mark.slow
def test_roads_as_ray_tasks_give_the_plain_run_and_resume_only_the_missing(tmp_path, monkeypatch):
    """A local two-CPU Ray gives the plain run's file byte for byte; interrupted after its
    first road and run again, it submits the missing road only."""
    args = ["bound", "--scenarios", "half:C@20", *TINY]
    plain, ray_run = tmp_path / "plain", tmp_path / "ray"
    assert main([*args, "--out", str(plain)]) == 0
    write = bounds.write

    def interrupted(*a, **k):  # the first road written, then Ctrl-C
        write(*a, **k)
        raise KeyboardInterrupt

    monkeypatch.setattr(bound_cli, "write", interrupted)
    assert main([*args, "--out", str(ray_run), "--address", "--cpus", "2"]) == 130
    monkeypatch.setattr(bound_cli, "write", write)
    name = "half:C@20-0.5s.npz"
    done = bounds.load(ray_run / name)[0]["seeds"]
    missing = [s for s in bounds.load(plain / name)[0]["seeds"] if s not in done]
    assert len(done) == 1 and len(missing) == 1
    submitted = []
    solved = bound_cli._solved

    def recording(arguments, todo):
        submitted.extend(seed for _, seed in todo)
        return solved(arguments, todo)

    monkeypatch.setattr(bound_cli, "_solved", recording)
    assert main([*args, "--out", str(ray_run), "--address", "--cpus", "2"]) == 0
    assert submitted == missing
    assert (ray_run / name).read_bytes() == (plain / name).read_bytes()
