"""``mr-suspension bound``: compute the clairvoyant bounds that ``compare`` replays.

    mr-suspension bound [--scenarios C@20,B@30,D@10,bump@10] [--seeds 16] [--out DIR] ...
    mr-suspension bound --scenarios full:C@20,half:C@20 --address --cpus 2

Each road seed is optimised on its own (its problem does not share anything with the other
roads'), here one after another or, with ``--address``, as Ray tasks (a Ray started on this
machine with ``--cpus`` CPUs, or the cluster at ``--address auto`` or ``HOST:PORT``, as
``sweep`` runs), and written into its scenario's file as soon as it is done, atomically; a run
interrupted by Ctrl-C or SIGTERM keeps every finished road and exits 130, and the same
command run again skips the roads its files already hold for the same settings
(:data:`~mr_suspension_env.benchmark.bounds.KEYS`), so an interrupted run resumed gives the
same files, byte for byte, as one run straight through. A file of other settings in the
folder is replaced (the run says so first). One run per folder: two runs into one folder at
once would each write the roads they know of, and the last one's file stands.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
import time
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from tqdm import tqdm

from mr_suspension_env.base.arguments import count, names, output_folder, positive
from mr_suspension_env.benchmark import bound
from mr_suspension_env.benchmark.bounds import (
    FORMAT,
    GOALS,
    KEYS,
    commands_shape,
    file_name,
    load,
    passive_figures,
    scenario_config,
    settings,
    write,
)
from mr_suspension_env.benchmark.protocol import (
    EVALUATION_SEEDS_FROM,
    MOST_SEEDS,
    SCENARIOS,
    Scenario,
    parse_scenarios,
)

#: ``--address`` without a value: a Ray started on this machine.
LOCAL = "local"

BOUND_HELP = """\
Compute the clairvoyant bound of each scenario: for every road seed the command sequence that
gives the least a_w with deflection and tyre load no worse than 0 A ("comfort") and the least
deflection with a_w and tyre load no worse than 0 A ("deflection"), the whole road known.
Writes one file per scenario into --out, which compare reads with --bounds. Each road is
written when it is done: after an interruption (exit 130) the same command continues.
"""


def add_bound(commands: argparse._SubParsersAction) -> None:
    cmd = commands.add_parser(
        "bound",
        help="the clairvoyant bound of scenarios (what compare's bound rows replay)",
        description=BOUND_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmd.add_argument("--scenarios", default=",".join(SCENARIOS),
                     help="ROAD@SPEED, comma-separated; half: or full: before the road puts it "
                          f"on the half or full car (default {','.join(SCENARIOS)})")  # fmt: skip
    cmd.add_argument("--seeds", type=count("--seeds", 1, MOST_SEEDS), default=16,
                     help=f"road seeds, 1 to {MOST_SEEDS} (16)")  # fmt: skip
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
    cmd.add_argument("--address", nargs="?", const=LOCAL, default=None,
                     help="the roads as Ray tasks: alone, on a Ray started on this machine "
                          "(--cpus); with auto or HOST:PORT, on that Ray cluster (every node "
                          "needs the package; the files are written here)")  # fmt: skip
    cmd.add_argument("--cpus", type=count("--cpus", 1), default=None,
                     help="CPUs of the local Ray of --address (default: all)")  # fmt: skip
    cmd.add_argument("--no-progress", action="store_true", help="no progress bar")
    cmd.set_defaults(run=run_bound)


class Stopped(Exception):
    """SIGTERM, raised where the run is (Ctrl-C raises KeyboardInterrupt)."""


def _stop(signum: int, frame: Any) -> None:
    raise Stopped


class Planned(NamedTuple):
    """A scenario of the run: its configuration, its file and the file's content so far."""

    scenario: Scenario
    config: Any
    path: Path
    meta: dict
    commands: dict[str, np.ndarray]


def _plan(args: argparse.Namespace) -> tuple[Path, list[Planned]]:
    """The output folder (probed) and every scenario's plan; every check that can fail is
    made here, before any road is optimised."""
    if args.cpus is not None and args.address != LOCAL:
        raise ValueError("--cpus is the local Ray's: give it with --address alone (a "
                         "cluster's CPUs are its own)")  # fmt: skip
    scenarios = parse_scenarios(names(args.scenarios), args.episode_length)
    out = output_folder(args.out)
    plan = []
    for scenario in scenarios:
        config = scenario_config(scenario, args.damper, args.vehicle)
        bound.Ride.check(config)
        path = out / file_name(scenario)
        if path.exists() and not path.is_file():
            raise ValueError(f"{path} is in the way of the bound file: move it")
        wanted = settings(scenario, args.damper, args.vehicle, args.iterations)
        plan.append(Planned(scenario, config, path, *_held(path, wanted)))
    return out, plan


def _held(path: Path, wanted: dict) -> tuple[dict, dict[str, np.ndarray]]:
    """The file's settings and commands if it holds roads of the ``wanted`` settings, else an
    empty file of them (saying so when it replaces one); a damaged file is a ValueError."""
    if path.is_file():
        try:
            meta, commands = load(path)
        except ValueError as error:
            raise ValueError(f"{error}: move it or choose another --out") from None
        # a file of all roads in one problem (the recorded bounds before format 2 came this
        # way) is not extended with roads optimised one at a time
        if "optimised" not in meta and all(meta[key] == wanted[key] for key in KEYS):
            return meta, commands
        print(f"note: {path} holds a bound of other settings (or of all its roads in one "
              "problem); it will be replaced", file=sys.stderr)  # fmt: skip
    periods = round(wanted["episode_length_s"] / wanted["control_period"])
    shape = commands_shape(wanted["scenario"], 0, periods)
    empty = {goal: np.zeros(shape, dtype=np.float32) for goal in GOALS}
    meta = {"format": FORMAT, **wanted, "seeds": [], "passive": [],
            "goals": {goal: {"evaluations": [], "change_pct": {}} for goal in GOALS}}  # fmt: skip
    return meta, empty


def _add_road(meta: dict, commands: dict, seed: int, passive: np.ndarray, found: dict) -> None:
    """Put the optimised road ``seed`` into the file's content, in seed order."""
    seeds = sorted([*meta["seeds"], seed])
    at = seeds.index(seed)
    meta["seeds"] = seeds
    meta["passive"].insert(at, [float(f) for f in passive])
    for goal, result in found.items():
        commands[goal] = np.insert(commands[goal], at, result.commands[0], axis=0)
        summary = meta["goals"][goal]
        summary["evaluations"].insert(at, result.evaluations)
        for k, figure in enumerate(result.names):
            change = round(float(100 * result.change()[0, k]), 3)
            summary["change_pct"].setdefault(figure, []).insert(at, change)


def _command(args: argparse.Namespace) -> str:
    """The command line of this run, every option spelled out."""
    options = ("scenarios", "seeds", "first_seed", "episode_length", "damper", "vehicle",
               "iterations", "out")  # fmt: skip
    words = [f"--{name.replace('_', '-')} {shlex.quote(str(getattr(args, name)))}"
             for name in options]  # fmt: skip
    if args.address is not None:
        words.append("--address" + ("" if args.address == LOCAL else f" {args.address}"))
    if args.cpus is not None:
        words.append(f"--cpus {args.cpus}")
    return "mr-suspension bound " + " ".join(words)


def solve_road(scenario: Scenario, damper: str, vehicle: str, iterations: int,
               seed: int) -> tuple[Scenario, int, np.ndarray, dict[str, bound.Bound]]:  # fmt: skip
    """One road's bound: both problems optimised on the road of ``seed`` and its 0 A figures
    in the environment (a Ray task with ``--address``: it depends on its arguments only)."""
    config = scenario_config(scenario, damper, vehicle)
    ride = bound.ride_of(config, [seed])
    found = {g: bound.optimise(config, [seed], g, iterations, ride=ride) for g in GOALS}
    return scenario, seed, passive_figures(scenario, [seed], damper, vehicle)[0], found


def _solved(args: argparse.Namespace, todo: list[tuple[Planned, int]]):
    """Each road's :func:`solve_road`, as it is done: one after another here, or as Ray tasks
    (``--address``) in the order they finish."""
    options = (args.damper, args.vehicle, args.iterations)
    if args.address is None:
        for planned, seed in todo:
            yield solve_road(planned.scenario, *options, seed)
        return
    import ray

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if args.address == LOCAL:
        ray.init(num_cpus=args.cpus, include_dashboard=False, configure_logging=False)
    else:
        ray.init(address=args.address, configure_logging=False)
    try:
        task = ray.remote(num_cpus=1)(solve_road)
        pending = [task.remote(planned.scenario, *options, seed) for planned, seed in todo]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        ray.shutdown()  # a task still running is stopped with its Ray


def run_bound(args: argparse.Namespace) -> int:
    try:
        out, plan = _plan(args)
    except (ValueError, TypeError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    todo = [(planned, seed) for planned in plan for seed in seeds
            if seed not in planned.meta["seeds"]]  # fmt: skip
    by_name = {planned.scenario.name: planned for planned in plan}
    previous = signal.signal(signal.SIGTERM, _stop)
    started = time.perf_counter()
    try:
        with tqdm(total=len(todo), unit=" roads", desc="bound", file=sys.stderr,
                  disable=args.no_progress) as bar:  # fmt: skip
            for scenario, seed, passive, found in _solved(args, todo):
                planned = by_name[scenario.name]
                bar.set_postfix_str(f"{scenario.name}, seed {seed}")
                _add_road(planned.meta, planned.commands, seed, passive, found)
                write(planned.path, planned.meta, planned.commands)
                bar.update()
    except (KeyboardInterrupt, Stopped):
        # what is on the disk (a road interrupted while it was written is not)
        done = sum(len(load(p.path)[0]["seeds"]) for p in plan if p.path.is_file())
        print(f"\ninterrupted: the {done} roads finished are in {out}; the same command "
              f"continues:\n  {_command(args)}", file=sys.stderr)  # fmt: skip
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    for planned in plan:
        meta = planned.meta
        rows = [meta["seeds"].index(s) for s in seeds]
        parts = []
        for goal in GOALS:
            change = meta["goals"][goal]["change_pct"]
            means = [np.mean(np.asarray(change[f])[rows]) for f in bound.FIGURES]
            parts.append(f"{goal}: a_w {means[0]:+.1f} %, deflection {means[1]:+.1f} %, "
                         f"tyre load {means[2]:+.1f} %")  # fmt: skip
        print(f"{planned.scenario.name}: {'; '.join(parts)} -> {planned.path}")
    print(f"took {time.perf_counter() - started:.0f} s")
    return 0
