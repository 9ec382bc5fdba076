"""The recorded clairvoyant bounds, their replay in ``compare``, and ``mr-suspension bound``.

    mr-suspension bound [--scenarios C@20,B@30,D@10,bump@10] [--seeds 16] [--out DIR] ...

A bound file holds, for one scenario and episode length, the optimised commands of both
problems (:data:`~mr_suspension_env.benchmark.bound.GOALS`) for each road seed, and what they
were computed for (damper, vehicle, control period, the command). The bounds of the default
scenarios are recorded in the package (:data:`RECORDED`), for the default run and for
``--quick``; ``compare`` replays them (:class:`Replay`) as the rows ``bound [clairvoyant,
comfort]`` and ``bound [clairvoyant, deflection]`` when a folder holds a bound of every
scenario of the run for its seeds, damper, vehicle and control period.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mr_suspension_env.base.arguments import count, names, positive
from mr_suspension_env.benchmark import bound
from mr_suspension_env.benchmark.protocol import (
    EVALUATION_SEEDS_FROM,
    SCENARIOS,
    Scenario,
    parse_scenario,
)
from mr_suspension_env.controllers.base import Controller, Readings
from mr_suspension_env.controllers.evaluate import Policy
from mr_suspension_env.envs.spec import make_config

#: The bounds recorded with the package.
RECORDED = Path(__file__).with_name("bounds")
#: The goals in the order of the table's rows.
GOALS = tuple(bound.GOALS)


def bound_name(goal: str) -> str:
    """The table's name of the bound of ``goal``: it reads the road ahead, and says so."""
    return f"bound [clairvoyant, {goal}]"


def file_name(scenario: Scenario) -> str:
    return f"{scenario.name}-{scenario.episode_length:g}s.npz"


#: What a bound file was computed for; a file's seeds share them.
KEYS = ("scenario", "episode_length_s", "damper", "vehicle", "control_period")


def save(folder: Path, scenario: Scenario, bounds: dict, settings: dict[str, Any]) -> Path:
    """Write the :class:`~mr_suspension_env.benchmark.bound.Bound` of each goal of
    ``scenario`` (``bounds``: goal -> Bound, one set of seeds) with ``settings`` (damper,
    vehicle, control period, the command, iterations). A file of the same scenario and settings
    in ``folder`` keeps its other seeds (the default run's and ``--quick``'s bump share one
    file); one of other settings is replaced, and the run says so."""
    first = next(iter(bounds.values()))
    meta = {
        "scenario": scenario.name,
        "episode_length_s": scenario.episode_length,
        **{key: settings[key] for key in KEYS[2:]},
    }
    run = {
        "command": settings["command"],
        "iterations": settings["iterations"],
        "seeds": first.seeds,
        "goals": {goal: b.summary() for goal, b in bounds.items()},
    }
    seeds, commands, runs = list(first.seeds), {g: b.commands for g, b in bounds.items()}, [run]
    path = folder / file_name(scenario)
    if path.is_file():
        old, recorded = load(path)
        if all(old.get(key) == meta[key] for key in KEYS):
            kept = [k for k, seed in enumerate(old["seeds"]) if seed not in seeds]
            seeds = [old["seeds"][k] for k in kept] + seeds
            commands = {g: np.concatenate([recorded[g][kept], c]) for g, c in commands.items()}
            runs = old["runs"] + runs
        else:
            print(f"note: {path} held the bound of other settings; replaced", file=sys.stderr)
    folder.mkdir(parents=True, exist_ok=True)
    meta |= {"seeds": seeds, "runs": runs}
    np.savez_compressed(path, meta=np.array(json.dumps(meta)), **commands)
    return path


def load(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(settings, {goal: commands (roads, periods)}) of a bound file."""
    try:
        with np.load(path) as data:
            meta = json.loads(str(data["meta"]))
            commands = {goal: data[goal] for goal in GOALS}
        lacking = [key for key in (*KEYS, "seeds", "runs") if key not in meta]
        if lacking:
            raise KeyError(f"its settings lack {lacking}")
        shape = (len(meta["seeds"]), round(meta["episode_length_s"] / meta["control_period"]))
        if any(c.shape != shape for c in commands.values()):
            raise ValueError(f"its commands are not of shape {shape}")
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path} is not a bound file of mr-suspension bound ({error})") from None
    return meta, commands


def find(
    folder: Path, scenario: Scenario, seeds: Sequence[int], env: dict[str, Any]
) -> dict[str, np.ndarray] | str:
    """The recorded commands {goal: (len(seeds), periods)} of ``scenario`` in ``folder`` for
    ``seeds`` and the environment options ``env`` (damper, vehicle, control period), or why
    there are none."""
    path = folder / file_name(scenario)
    if not path.is_file():
        return f"no bound of {scenario.name} ({scenario.episode_length:g} s) in {folder}"
    meta, commands = load(path)
    for key, value in env.items():
        if meta.get(key) != value:
            return (
                f"the bound of {scenario.name} in {path} is for {key}={meta.get(key)!r}, "
                f"not {value!r}"
            )
    rows = {seed: k for k, seed in enumerate(meta["seeds"])}
    missing = [s for s in seeds if s not in rows]
    if missing:
        shown = ", ".join(str(s) for s in missing[:3]) + (", ..." if len(missing) > 3 else "")
        return f"the bound of {scenario.name} in {path} lacks the seeds {shown}"
    return {goal: c[[rows[s] for s in seeds]] for goal, c in commands.items()}


class Replay(Controller):
    """Open loop: car k of the batch plays ``commands[k]`` [A], one command per step (the
    clairvoyant commands recorded for the road of its seed); it reads no observation."""

    def __init__(self, env: Any, commands: np.ndarray) -> None:
        super().__init__(env)
        self.commands = np.asarray(commands, dtype=float)
        self.step = 0

    def reset(self) -> None:
        self.step = 0

    def current(self, x: Readings) -> np.ndarray:
        cars = next(iter(x.values())).shape[0]
        if cars != self.commands.shape[0] or self.step >= self.commands.shape[1]:
            raise ValueError(
                f"the replay holds {self.commands.shape[1]} steps of {self.commands.shape[0]} "
                f"cars; asked for step {self.step} of {cars}"
            )
        self.step += 1
        return self.commands[:, self.step - 1]


def bound_policies(
    folder: Path, scenarios: Sequence[Scenario], seeds: Sequence[int], env: dict[str, Any]
) -> tuple[dict[str, list[Policy]], list[str]]:
    """The replayed bounds of every scenario ({scenario name: policies}), or none and the
    reasons when a scenario has no bound for these seeds and options."""
    found = {s.name: find(folder, s, seeds, env) for s in scenarios}
    missing = [why for why in found.values() if isinstance(why, str)]
    if missing:
        return {}, missing
    policies = {
        name: [
            Policy(bound_name(goal), lambda e, c=commands[goal]: Replay(e, c), kind="bound")
            for goal in GOALS
        ]
        for name, commands in found.items()
    }
    return policies, []


# ------------------------------------------------------------------ mr-suspension bound
BOUND_HELP = """\
Compute the clairvoyant bound of each scenario: for every road seed the command sequence that
gives the least a_w with deflection and tyre load no worse than 0 A ("comfort") and the least
deflection with a_w and tyre load no worse than 0 A ("deflection"), the whole road known.
Writes one file per scenario into --out, which compare reads with --bounds.
"""


def add_bound(commands: argparse._SubParsersAction) -> None:
    cmd = commands.add_parser(
        "bound",
        help="the clairvoyant bound of scenarios (what compare's bound rows replay)",
        description=BOUND_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmd.add_argument("--scenarios", default=",".join(SCENARIOS), help="ROAD@SPEED, comma-separated")
    cmd.add_argument("--seeds", type=count("--seeds", 1), default=16, help="road seeds (16)")
    cmd.add_argument(
        "--first-seed",
        type=count("--first-seed", EVALUATION_SEEDS_FROM),
        default=EVALUATION_SEEDS_FROM,
        help=f"first evaluation seed, >= {EVALUATION_SEEDS_FROM}",
    )
    cmd.add_argument(
        "--episode-length",
        type=positive("--episode-length"),
        default=20.0,
        help="seconds per random-road episode (20; a bump runs 4 s)",
    )
    cmd.add_argument("--damper", default="anfis", help="anfis, linear or a parameter file")
    cmd.add_argument("--vehicle", default="suv", help="suv or compact (default suv)")
    cmd.add_argument(
        "--iterations",
        type=count("--iterations", 1),
        default=bound.ITERATIONS,
        help=f"L-BFGS-B iterations per penalty round ({bound.ITERATIONS})",
    )
    cmd.add_argument("--out", default="bounds", help="output folder (default ./bounds)")
    cmd.set_defaults(run=run_bound)


def run_bound(args: argparse.Namespace) -> int:
    try:
        scenarios = [parse_scenario(s, args.episode_length) for s in names(args.scenarios)]
        env = {"damper": args.damper, "vehicle": args.vehicle}
        configs = [make_config(**env, **s.env_kwargs()) for s in scenarios]
        for config in configs:
            bound.Ride.check(config)
    except (ValueError, TypeError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    settings = {
        **env,
        "control_period": configs[0].control_period,
        "command": "mr-suspension bound " + " ".join(sys.argv[2:]),
        "iterations": args.iterations,
    }
    for scenario, config in zip(scenarios, configs, strict=True):
        started = time.perf_counter()
        ride = bound.Ride(config, seeds)
        found = {g: bound.optimise(config, seeds, g, args.iterations, ride=ride) for g in GOALS}
        path = save(Path(args.out), scenario, found, settings)
        changes = {goal: 100 * b.change().mean(axis=0) for goal, b in found.items()}
        summary = "; ".join(
            f"{goal}: a_w {c[0]:+.1f} %, deflection {c[1]:+.1f} %, tyre load {c[2]:+.1f} %"
            for goal, c in changes.items()
        )
        print(f"{scenario.name}: {summary} ({time.perf_counter() - started:.0f} s) -> {path}")
    return 0
