"""The ``train`` and ``sweep`` commands of ``mr-suspension``: Stable-Baselines3 agents from the
command line, one run or a sweep of them on Ray Tune.

Importing this module imports neither Stable-Baselines3, PyYAML nor Ray; running the commands
does.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from mr_suspension_env.agents import ALGOS
from mr_suspension_env.base.arguments import count, names, output_folder, positive
from mr_suspension_env.benchmark.cli import add_compare
from mr_suspension_env.benchmark.protocol import CONTROLLERS, parse_scenario
from mr_suspension_env.envs import check_env_kwargs
from mr_suspension_env.envs.spec import make_config

#: The environment options a sweep's benchmark takes from its --env-kwargs: the model the
#: agents were trained for and their sensors (the rest is the benchmark's own).
DESIGN = ("damper", "vehicle", "preview")

TRAIN_HELP = """\
Train a Stable-Baselines3 agent on the MR quarter, half or full car ("car" in --env-kwargs)
with the hyper-parameters of
agents/hyperparams/<algo>.yml (rl-zoo3's format), collecting through the native vector
environment; evaluates on validation road seeds (from 900,000) during training, writes
checkpoints, TensorBoard logs and a run folder <out>/<algo>-seed<seed>/ (config.yaml,
model.zip, vecnormalize.pkl, evaluations.csv, learning_curve.png). --resume <run folder>
continues a run with its step count and normalisation statistics.
"""


def add_train(commands: argparse._SubParsersAction) -> None:
    run = commands.add_parser(
        "train",
        help="train a Stable-Baselines3 agent",
        description=TRAIN_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("--algo", choices=ALGOS, default="ppo",
                     help="the Stable-Baselines3 algorithm (default ppo)")  # fmt: skip
    run.add_argument(
        "--seed",
        type=count("--seed", 0),
        default=None,
        help="training seed: cars seed .. seed + n_envs - 1 (default 0; a resume keeps the run's)",
    )
    _training_options(run, "in all")
    run.add_argument("--out", default="runs", help="folder of the run folders (default ./runs)")
    run.add_argument("--resume", default=None, metavar="RUN", help="continue this run folder")
    run.add_argument(
        "--save-replay-buffer",
        action="store_true",
        help="keep SAC/TD3 replay buffers with the checkpoints",
    )
    run.add_argument(
        "--threads",
        type=count("--threads", 1),
        default=1,
        help="torch threads (default 1: faster than two on a two-core machine)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(run=train_command)


def _training_options(run: argparse.ArgumentParser, budget: str) -> None:
    """The options of a training run, shared by ``train`` and ``sweep`` (``budget``: what
    --timesteps counts, "in all" or "per trial")."""
    run.add_argument(
        "--timesteps",
        type=count("--timesteps", 1),
        default=None,
        help=f"environment steps {budget} (default: n_timesteps of the file)",
    )
    run.add_argument(
        "--env-kwargs",
        default=None,
        help='environment arguments as JSON, e.g. \'{"observation": "kalman"}\'; "car": "half" '
        'or "full" trains on the half or full car (MRHalfCar-v0, MRFullCar-v0)',
    )
    run.add_argument("--hyperparams", default=None, help="an rl-zoo3 YAML file (default ours)")
    run.add_argument(
        "--eval-freq",
        type=count("--eval-freq", 1),
        default=None,
        help="environment steps between evaluations on the validation roads (default 20000; "
        "a resume keeps the run's)",
    )
    run.add_argument(
        "--eval-cars",
        type=count("--eval-cars", 1),
        default=16,
        help="validation roads per evaluation (default 16)",
    )
    run.add_argument(
        "--checkpoint-freq",
        type=count("--checkpoint-freq", 1),
        default=None,
        help="environment steps between checkpoints (default 100000; a resume keeps the run's)",
    )


def train_command(args: argparse.Namespace) -> int:
    try:
        from mr_suspension_env.agents.config import parse_env_kwargs
        from mr_suspension_env.agents.train import TrainingInterrupted, train
    except ImportError as error:
        print(f"train needs Stable-Baselines3: pip install -e '.[rl]' ({error})", file=sys.stderr)
        return 2
    try:
        # a resume takes the run's environment unless --env-kwargs is given
        env_kwargs = None if args.env_kwargs is None else parse_env_kwargs(args.env_kwargs)
        if env_kwargs is not None or args.resume is None:
            env_kwargs = env_kwargs or {}
            check_env_kwargs(env_kwargs)  # a bad argument fails now, not after the set-up
        run = train(
            args.algo,
            args.timesteps,
            args.seed,
            env_kwargs,
            args.hyperparams,
            args.out,
            args.resume,
            args.eval_freq,
            args.eval_cars,
            args.checkpoint_freq,
            not args.no_progress,
            args.save_replay_buffer,
            command="mr-suspension " + " ".join(sys.argv[1:]),
            threads=args.threads,
        )
    except (ValueError, TypeError, FileNotFoundError, FileExistsError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except TrainingInterrupted as stop:
        print(stop, file=sys.stderr)
        return 130  # the shell's code for an interrupted command
    print(f"wrote {run}")
    return 0


SWEEP_HELP = """\
Train agents over algorithms x training seeds x variants (exact, randomised: domain
randomisation), optionally over a hyper-parameter grid, with Ray Tune: a local Ray instance by
default, --address to join a cluster. Each trial is a run folder of mr-suspension train under
<out>/trials/<variant>/; it reports its validation evaluations to Tune and, at its end, its
comfort on the benchmark roads. --resume finishes an interrupted sweep (finished trials are
kept). At the end, compare runs every trial's agent with the classical controllers on the same
roads (<out>/benchmark) with the aggregate over seeds (rliable: IQM, mean, probability of
improvement, performance profiles). Needs the sweep extra: pip install -e '.[rl,sweep]'.
"""


def _grid_entry(text: str) -> tuple[str, list[Any]]:
    """``--grid NAME=V1,V2``: a hyper-parameter and its values (numbers where they parse)."""
    name, _, values = text.partition("=")
    if not name or not values:
        raise argparse.ArgumentTypeError(f"--grid takes NAME=V1,V2,...; got {text!r}")

    def value(part: str) -> Any:
        for kind in (int, float):
            try:
                return kind(part)
            except ValueError:
                pass
        return part

    return name.strip(), [value(part) for part in names(values)]


def add_sweep(commands: argparse._SubParsersAction) -> None:
    run = commands.add_parser(
        "sweep",
        help="train agents over algorithms x seeds x variants on Ray Tune",
        description=SWEEP_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("--out", required=True, help="the sweep's folder")
    run.add_argument("--algos", type=names, default=["ppo"], help="comma-separated (default ppo)")
    run.add_argument(
        "--seeds",
        type=count("--seeds", 1),
        default=3,
        help="training seeds per algorithm and variant: 0, 1000, ... (default 3)",
    )
    run.add_argument(
        "--variants",
        type=names,
        default=["exact", "randomised"],
        help="comma-separated from exact, randomised (default both)",
    )
    run.add_argument(
        "--grid",
        type=_grid_entry,
        action="append",
        default=[],
        metavar="NAME=V,..",
        help="a hyper-parameter's values to sweep (repeatable)",
    )
    _training_options(run, "per trial")
    run.add_argument(
        "--scenario",
        default="C@20",
        help="the scenario each trial is benchmarked on at its end (default C@20)",
    )
    run.add_argument(
        "--scenarios",
        default="C@20,B@30,D@10",
        help="the tasks of the aggregate (default C@20,B@30,D@10)",
    )
    run.add_argument(
        "--controllers",
        default="all",
        help="the classical controllers of the final comparison, as compare takes them "
        "(default all)",
    )
    run.add_argument(
        "--benchmark-seeds",
        type=count("--benchmark-seeds", 1),
        default=16,
        help="evaluation roads of the benchmark (default 16)",
    )
    run.add_argument(
        "--episode-length",
        type=positive("--episode-length"),
        default=20.0,
        help="seconds per benchmark episode (default 20)",
    )
    run.add_argument(
        "--address",
        default=None,
        help="join this Ray cluster (auto or HOST:PORT) instead of a local Ray",
    )
    run.add_argument(
        "--cpus", type=count("--cpus", 1), default=None, help="CPUs of the local Ray (default: all)"
    )
    run.add_argument(
        "--cpus-per-trial",
        type=count("--cpus-per-trial", 1),
        default=1,
        help="CPUs each trial holds (default 1)",
    )
    run.add_argument(
        "--max-concurrent",
        type=count("--max-concurrent", 1),
        default=None,
        help="trials at once at most (default: as the CPUs allow)",
    )
    run.add_argument("--resume", action="store_true", help="finish the sweep in --out")
    run.add_argument(
        "--aggregate-only",
        action="store_true",
        help="no training: benchmark and aggregate the finished trials in --out",
    )
    run.add_argument(
        "--no-compare",
        action="store_true",
        help="train only, no final comparison (run it later with --aggregate-only)",
    )
    run.set_defaults(run=sweep_command)


def _sweep_settings(
    args: argparse.Namespace, env_kwargs: dict[str, Any], variants: dict[str, dict[str, Any]]
) -> dict[str, Any]:
    """The settings every trial reads, after checking what would fail only later: in a trial,
    after the training, or forever pending."""
    for scenario in [*names(args.scenarios), args.scenario]:
        parse_scenario(scenario, args.episode_length)  # a bad name fails now
    if "randomise" in env_kwargs:
        raise ValueError("--env-kwargs: the variants set randomise (exact: off, randomised: on)")
    for variant in args.variants:  # each variant's environment, as its trials will make it
        make_config(**env_kwargs, **variants.get(variant, {}))
    if args.controllers not in ("all", "none"):
        unknown = [name for name in names(args.controllers) if name not in CONTROLLERS]
        if unknown:
            raise ValueError(f"--controllers: unknown {unknown}; choose from {list(CONTROLLERS)}")
    if args.cpus is not None and args.cpus_per_trial > args.cpus:
        raise ValueError(f"--cpus-per-trial {args.cpus_per_trial} exceeds --cpus {args.cpus}: "
                         "no trial could start")  # fmt: skip
    if args.timesteps is not None and any(name == "n_timesteps" for name, _ in args.grid):
        raise ValueError("--grid n_timesteps sets each trial's budget: leave out --timesteps")
    return {
        "sweep": str(Path(args.out).resolve()),
        "timesteps": args.timesteps,
        "env_kwargs": env_kwargs,
        "design": {key: env_kwargs[key] for key in DESIGN if key in env_kwargs},
        "hyperparams": None if args.hyperparams is None else str(Path(args.hyperparams).resolve()),
        "eval_freq": args.eval_freq,
        "n_eval": args.eval_cars,
        "checkpoint_freq": args.checkpoint_freq,
        "scenario": args.scenario,
        "scenarios": args.scenarios,
        "controllers": args.controllers,
        "benchmark_seeds": args.benchmark_seeds,
        "episode_length": args.episode_length,
        "cpus_per_trial": args.cpus_per_trial,
        "command": "mr-suspension " + " ".join(sys.argv[1:]),
    }


def sweep_command(args: argparse.Namespace) -> int:
    try:
        from mr_suspension_env.agents.config import parse_env_kwargs
        from mr_suspension_env.agents.sweep import (
            VARIANTS,
            check_budgets,
            print_results,
            settings_of,
            sweep,
            trials,
        )
    except ImportError as error:
        print(f"sweep needs Ray Tune and rliable: pip install -e '.[rl,sweep]' ({error})",
              file=sys.stderr)  # fmt: skip
        return 2
    out, failed = Path(args.out), False
    try:
        if args.resume or args.aggregate_only:
            settings = settings_of(out)
        else:
            if not args.out.strip():
                raise ValueError("--out needs a folder name; got an empty one")
            trial_list = trials(args.algos, args.seeds, args.variants, dict(args.grid))
            env_kwargs = parse_env_kwargs(args.env_kwargs or "{}")
            settings = _sweep_settings(args, env_kwargs, VARIANTS)
            check_budgets(trial_list, settings)
            out = output_folder(args.out)  # last: a refused sweep leaves no folder
        if not args.aggregate_only:
            results = sweep(out, settings, [] if args.resume else trial_list, args.address,
                            args.cpus, args.resume, args.max_concurrent)  # fmt: skip
            print_results(results)
            if any(entry["status"] == "unfinished" for entry in results):
                print(f"interrupted: finish it with mr-suspension sweep --out {out} --resume",
                      file=sys.stderr)  # fmt: skip
                return 130
            failed = any(entry["status"] == "error" for entry in results)
    except (ValueError, TypeError, FileNotFoundError, FileExistsError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    code = 0 if args.no_compare else _benchmark_sweep(out, settings)
    if failed:  # the finished trials are compared; the command still fails
        print("some trials failed (above); --resume runs them again", file=sys.stderr)
        return 1
    return code


def _benchmark_sweep(out: Path, settings: dict[str, Any]) -> int:
    """compare with every finished trial's agent and the classical controllers, and the
    aggregate over seeds, into <out>/benchmark."""
    parser = argparse.ArgumentParser(prog="mr-suspension")
    add_compare(parser.add_subparsers())
    argv = ["compare", "--agents-from", str(out), "--no-shipped", "--scenarios",
            settings["scenarios"], "--seeds", str(settings["benchmark_seeds"]),
            "--episode-length", str(settings["episode_length"]), "--frequencies", "0",
            "--controllers", settings["controllers"], "--out", str(out / "benchmark"),
            "--no-progress"]  # fmt: skip
    design = settings["design"]
    argv += [f"--{key}={design[key]}" for key in ("damper", "vehicle") if key in design]
    argv += ["--preview"] if design.get("preview") else []
    args = parser.parse_args(argv)
    return args.run(args)
