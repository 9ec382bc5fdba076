"""The ``compare`` command of ``mr-suspension``: the benchmark from the command line.

    mr-suspension compare [--quick] [--scenarios C@20,B@30,D@10,bump@10] [--seeds 16] ...

Trained agents (``--agent`` and the shipped ones) are loaded only when there are any to run:
Stable-Baselines3, torch and PyYAML are imported for them alone.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mr_suspension_env.agents import shipped_agents
from mr_suspension_env.base.arguments import count, names, output_folder, positive
from mr_suspension_env.base.jit import COMPILED_SECONDS
from mr_suspension_env.benchmark.aggregate import PROFILES, aggregate, profile_figure
from mr_suspension_env.benchmark.aggregate import markdown as aggregate_markdown
from mr_suspension_env.benchmark.bounds import RECORDED, bound_policies
from mr_suspension_env.benchmark.protocol import (
    ADJOINT_CONTROLLERS,
    BODY_CONTROLLERS,
    CONTROLLERS,
    EVALUATION_SEEDS_FROM,
    MOST_SEEDS,
    PASSIVE_CURRENTS,
    PREVIEW_CONTROLLERS,
    SCENARIOS,
    body_controller_policies,
    controller_policies,
    parse_scenarios,
    passive_policies,
)
from mr_suspension_env.benchmark.report import COLUMNS, text, write
from mr_suspension_env.benchmark.robustness import OTHER_MODEL, robustness
from mr_suspension_env.benchmark.robustness import markdown as robustness_markdown
from mr_suspension_env.benchmark.runner import compare as run_compare
from mr_suspension_env.benchmark.runner import compile_first, work
from mr_suspension_env.benchmark.trained import agent_policies, sweep_agent_policies
from mr_suspension_env.envs.body_spec import make_body_config
from mr_suspension_env.envs.spec import make_config
from mr_suspension_env.fingerprint import provenance

#: Frequencies [Hz] of the transmissibility: log-spaced over 0.5-20 Hz.
LOWEST, HIGHEST = 0.5, 20.0

COMPARE_HELP = """\
Run the benchmark: the passive frontier (constant currents), every classical controller on the
Kalman estimate from noisy sensors, LQR on the true state as a reference ("[privileged]") and
any trained agent, on the same evaluation road seeds (from 1,000,000 up; tuning and training
use lower seeds), through the native vector environment. Writes results.csv, results.md,
results.json and the figures frontier.png, bars.png, transmissibility.png and bump.png into
--out, and prints the tables. Means carry a 95 % interval over the seeds; changes are paired
against 0 A on the same roads.
"""


def _currents(text: str) -> list[float]:
    try:
        values = sorted({round(float(part), 6) for part in names(text)})
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--currents takes comma-separated currents in A, e.g. 0,0.4,0.8; got {text!r}"
        ) from None
    if len(values) < 2 or values[0] != 0.0 or not all(0 <= v <= 0.8 for v in values):
        raise argparse.ArgumentTypeError(
            f"--currents needs 0 A (the reference) and at least one more current in [0, 0.8] A; "
            f"got {text!r}"
        )
    return values


def add_compare(commands: argparse._SubParsersAction) -> None:
    cmp = commands.add_parser(
        "compare",
        help="the benchmark: controllers against passive",
        description=COMPARE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    cmp.add_argument(
        "--scenarios",
        default=",".join(SCENARIOS),
        help="comma-separated ROAD@SPEED [m/s]: an ISO 8608 class A-H, or bump or "
        "pothole; the first is the headline of the frontier "
        f"(default {','.join(SCENARIOS)})",
    )
    cmp.add_argument(
        "--seeds",
        type=count("--seeds", 2, MOST_SEEDS),
        default=None,
        help=f"road seeds per scenario, 2 to {MOST_SEEDS} (default 16; --quick 4)",
    )
    cmp.add_argument(
        "--first-seed",
        type=count("--first-seed", EVALUATION_SEEDS_FROM),
        default=EVALUATION_SEEDS_FROM,
        help=f"first evaluation seed, >= {EVALUATION_SEEDS_FROM}",
    )
    cmp.add_argument(
        "--episode-length",
        type=positive("--episode-length"),
        default=None,
        help="seconds per random-road episode (default 20; --quick 4; a bump runs 4 s)",
    )
    cmp.add_argument(
        "--damper", default="anfis", help="anfis, lugre, linear or a parameter file (default anfis)"
    )
    cmp.add_argument("--vehicle", default="suv", help="suv or compact (default suv)")
    cmp.add_argument(
        "--controllers",
        default="all",
        help=f"comma-separated from {','.join(CONTROLLERS)}, or all or none",
    )
    cmp.add_argument("--no-reference", action="store_true", help="leave out LQR on the true state")
    cmp.add_argument(
        "--currents",
        type=_currents,
        default=None,
        help="constant currents of the passive frontier [A] (default 0,0.1,...,0.8)",
    )
    cmp.add_argument(
        "--agent",
        action="append",
        default=[],
        metavar="PATH",
        help="a trained agent's run folder or model file (repeatable); the agents shipped in "
        "agents/shipped/ are in the table unless --no-shipped",
    )
    cmp.add_argument(
        "--agents-from",
        action="append",
        default=[],
        type=Path,
        metavar="SWEEP",
        help="every finished trial of a sweep folder of mr-suspension sweep (repeatable); adds "
        "the aggregate over its seeds (aggregate.md, aggregate.json, aggregate_profiles.png)",
    )
    cmp.add_argument("--no-shipped", action="store_true", help="leave out the shipped agents")
    cmp.add_argument(
        "--allow-mismatch",
        action="store_true",
        help="run agents trained on another damper, vehicle or engine (physics fingerprint) too "
        "(their names say which)",
    )
    cmp.add_argument(
        "--frequencies",
        type=count("--frequencies", 0),
        default=None,
        help=f"sine frequencies of the transmissibility, log-spaced {LOWEST:g}-"
        f"{HIGHEST:g} Hz (default 10; --quick 0; 0 leaves it out)",
    )
    cmp.add_argument(
        "--amplitude",
        type=positive("--amplitude"),
        default=0.002,
        help="sine road amplitude [m] of the transmissibility (default 0.002)",
    )
    cmp.add_argument(
        "--out", default="compare-results", help="output folder (default ./compare-results)"
    )
    cmp.add_argument(
        "--quick",
        action="store_true",
        help="a first look: 4 seeds, 4 s episodes, no transmissibility (options given explicitly "
        "take precedence)",
    )
    cmp.add_argument(
        "--bounds",
        type=Path,
        default=RECORDED,
        metavar="DIR",
        help="where the clairvoyant bounds of the scenarios are (mr-suspension bound --out); "
        "default: those recorded with the package, for the default run and --quick",
    )
    cmp.add_argument("--no-bound", action="store_true", help="leave out the clairvoyant bound")
    cmp.add_argument(
        "--preview",
        action="store_true",
        help="every car has the road-preview sensor (the environment's preview=True); adds "
        f"{', '.join(PREVIEW_CONTROLLERS)}, and only agents trained with preview run",
    )
    cmp.add_argument(
        "--robustness",
        action="store_true",
        help="also drive every policy, built for the run's model, on the headline scenario with "
        "the other identified model of the damper (ANFIS <-> LuGre), a heavier and a lighter car "
        "and a randomised car (robustness.md)",
    )
    cmp.add_argument("--no-progress", action="store_true", help="no progress bar")
    cmp.set_defaults(run=compare)


#: The run's size by default and with --quick; options given explicitly take precedence.
FULL = {"seeds": 16, "episode_length": 20.0, "frequencies": 10}
QUICK = {"seeds": 4, "episode_length": 4.0, "frequencies": 0}


def _one_car(scenarios: list) -> str:
    """The one vehicle of the scenarios (a run compares policies on one vehicle)."""
    cars = sorted({scenario.car for scenario in scenarios})
    if len(cars) > 1:
        raise ValueError(f"one vehicle per compare run; the scenarios name {cars} (run one "
                         "compare per vehicle)")  # fmt: skip
    return cars[0]


def _chosen(args: argparse.Namespace, available: dict, config) -> list[str]:
    """The controllers of ``--controllers`` among ``available``; those that plan on the
    engine's adjoint left out (named, with a note; an error if named) for a damper with
    internal states, which the adjoint does not follow."""
    every = [c for c in available if args.preview or c not in PREVIEW_CONTROLLERS]
    chosen = {"all": every, "none": []}.get(args.controllers, names(args.controllers))
    if not config.damper.state_size:
        return chosen
    planning = [c for c in chosen if c in ADJOINT_CONTROLLERS]
    if planning and args.controllers != "all":
        raise ValueError(f"{', '.join(planning)}: the NMPC plans on the engine's adjoint, "
                         f"which needs a damper without internal states; --damper "
                         f"{args.damper} has {config.damper.state_size} internal "
                         "state(s)")  # fmt: skip
    if planning:
        print(f"note: {', '.join(planning)} left out: the NMPC needs a damper without "
              f"internal states", file=sys.stderr)  # fmt: skip
    return [c for c in chosen if c not in planning]


def _quarter_car_policies(args: argparse.Namespace, scenarios: list) -> tuple[list, dict, dict]:
    """The quarter car's policies, environment arguments and sweep groups."""
    env_kwargs = {"damper": args.damper, "vehicle": args.vehicle, "preview": args.preview}
    for scenario in scenarios:  # a bad name or length fails before anything loads
        config = make_config(**env_kwargs, **scenario.env_kwargs())
    chosen = _chosen(args, CONTROLLERS, config)
    policies = passive_policies(args.currents or list(PASSIVE_CURRENTS))
    policies += controller_policies(chosen, reference=not args.no_reference, preview=args.preview)
    taken: dict[str, Path | None] = {policy.name: None for policy in policies}
    mismatch = args.allow_mismatch
    match = {**env_kwargs, "car": "quarter"}  # what an agent was trained on, to match
    policies += agent_policies(args.agent, match, taken, allow_mismatch=mismatch)
    if args.agents_from and not any(scenario.random for scenario in scenarios):
        raise ValueError("--agents-from aggregates over random-road scenarios: name one")
    groups = sweep_agent_policies(args.agents_from, match, taken, mismatch)
    policies += [agent for agents in groups.values() for agent in agents]
    groups = {group: [agent.name for agent in agents] for group, agents in groups.items()}
    if not args.no_shipped:
        shipped = shipped_agents()
        policies += agent_policies(shipped, match, taken, shipped=True, allow_mismatch=mismatch)
    return policies, env_kwargs, groups


#: Options of compare that the half and full car do not take yet, and why.
_QUARTER_ONLY = {
    "agents_from": "mr-suspension sweep trains on the quarter car",
    "robustness": "the model-mismatch cases are the quarter car's",
}


def _body_car_policies(
    args: argparse.Namespace, scenarios: list, car: str
) -> tuple[list, dict, dict]:
    """The half or full car's policies (the passive frontier with every damper at one current,
    the per-corner laws and the body LQR) and environment arguments."""
    for option, why in _QUARTER_ONLY.items():
        if getattr(args, option):
            raise ValueError(f"--{option.replace('_', '-')} runs on the quarter car only ({why})")
    if args.vehicle != "suv":
        raise ValueError("the half and full car are the SUV's (HalfCarParams, FullCarParams): "
                         "leave out --vehicle")  # fmt: skip
    env_kwargs = {"damper": args.damper, "preview": args.preview}
    for scenario in scenarios:
        config = make_body_config(car, **env_kwargs, **scenario.env_kwargs())
    chosen = _chosen(args, BODY_CONTROLLERS, config)
    policies = passive_policies(args.currents or list(PASSIVE_CURRENTS), car)
    policies += body_controller_policies(chosen, reference=not args.no_reference,
                                         preview=args.preview)  # fmt: skip
    taken: dict[str, Path | None] = {policy.name: None for policy in policies}
    match = {"damper": args.damper, "vehicle": "suv", "preview": args.preview, "car": car}
    policies += agent_policies(args.agent, match, taken, allow_mismatch=args.allow_mismatch)
    if not args.no_shipped:
        policies += agent_policies(shipped_agents(), match, taken, shipped=True)
    return policies, env_kwargs, {}


def compare(args: argparse.Namespace) -> int:
    started, cpu_started = time.perf_counter(), time.process_time()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None  # not on Windows
    compiled = COMPILED_SECONDS[0]
    try:
        preset = QUICK if args.quick else FULL
        for key, value in preset.items():  # what the user gave explicitly stays
            if getattr(args, key) is None:
                setattr(args, key, value)
        scenarios = parse_scenarios(names(args.scenarios), args.episode_length)
        car = _one_car(scenarios)
        if car == "quarter":
            policies, env_kwargs, groups = _quarter_car_policies(args, scenarios)
        else:
            policies, env_kwargs, groups = _body_car_policies(args, scenarios, car)
        out = output_folder(args.out)
        seeds = list(range(args.first_seed, args.first_seed + args.seeds))
        compile_first(env_kwargs, car, len(seeds))
    except (ValueError, TypeError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    bounds: dict = {}
    if not args.no_bound:  # the bound is the damper's, the car's and the roads' (not the sensors')
        try:
            bounds, missing = bound_policies(args.bounds, scenarios, seeds, args.damper,
                                             args.vehicle)  # fmt: skip
        except ValueError as error:  # a damaged bound file, or one of another engine
            print(f"error: {error} (--no-bound leaves the bound out)", file=sys.stderr)
            return 2
        for why in missing:
            print(f"note: no bound rows: {why} (mr-suspension bound computes it)", file=sys.stderr)
    # the transmissibility's sine roads are the quarter car's
    sweep = args.frequencies if car == "quarter" else 0
    frequencies = list(np.geomspace(LOWEST, HIGHEST, sweep)) if sweep else []
    if len(frequencies) == 1:
        frequencies = [LOWEST]
    per_scenario = len(next(iter(bounds.values()), []))
    steps = work(scenarios, policies, seeds, frequencies, bounds=per_scenario)
    with tqdm(
        total=steps,
        unit=" car-steps",
        unit_scale=True,
        desc="compare",
        disable=args.no_progress,
        file=sys.stderr,
    ) as bar:
        result = run_compare(
            scenarios,
            policies,
            seeds,
            frequencies,
            progress=bar,
            amplitude=args.amplitude,
            bounds=bounds,
            **env_kwargs,
        )
    extra = {}
    if args.robustness:
        if args.damper not in OTHER_MODEL:
            print(f"note: robustness without the damper case: {args.damper} has no other "
                  f"identified model of the same damper (those are {', '.join(OTHER_MODEL)})",
                  file=sys.stderr)  # fmt: skip
        print(f"robustness: every policy on {scenarios[0].name} ...", file=sys.stderr)
        cases = robustness(scenarios[0], policies, seeds, env_kwargs, measured=result)
        extra["robustness.md"] = robustness_markdown(cases)
    if groups:
        summary = aggregate(result, groups)
        extra["aggregate.md"] = aggregate_markdown(summary)
        extra["aggregate.json"] = json.dumps(summary, indent=1)
    typed = sys.argv[1:2] == ["compare"]  # from the command line, not called from Python
    command = shlex.join(["mr-suspension", *sys.argv[1:]]) if typed else "mr-suspension compare"
    result.settings = {
        "command": command,
        "damper": args.damper,
        "vehicle": args.vehicle,
        "car": car,
        "preview": args.preview,
        "episode_length_s": args.episode_length,
        **provenance(car),
        **result.settings,
        # the whole command: start-up checks, compiles and the run (the machine's load beside)
        "wall_s": round(time.perf_counter() - started, 1),
        "cpu_s": round(time.process_time() - cpu_started, 1),
        "compile_s": round(COMPILED_SECONDS[0] - compiled, 1),
        "load_average_at_start": None if load is None else round(load, 2),
    }
    paths = write(result, out, extra)
    if groups:
        paths["profiles"] = profile_figure(summary, Path(out) / PROFILES)
    print(text(result))
    for name in ("robustness.md", "aggregate.md"):
        if name in extra:
            print(extra[name])
    compiling = result.settings["compile_s"]
    note = f", {compiling:.0f} s of it compiling" if compiling else ""
    written = sorted({Path(p).parent for p in paths.values()})
    files = ", ".join(Path(p).name for p in paths.values())
    where = str(written[0]) if len(written) == 1 else ", ".join(map(str, written))
    print(textwrap.fill(f"took {time.perf_counter() - started:.0f} s{note}; wrote {files} "
                        f"in {where}", COLUMNS))  # fmt: skip
    return 0
