"""The ``mr-suspension`` command: ``compare`` (the benchmark), ``train`` (an agent),
``fit-anfis`` (a damper model).

    mr-suspension compare [--quick] [--scenarios C@20,B@30,D@10,bump@10] [--seeds 16] ...

It lives here, at the top of the dependency order (``agents`` may use ``controllers`` and the
library; the library uses neither), because ``compare`` runs controllers and trained agents.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mr_suspension_env.cli import add_fit_anfis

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


def _names(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def _currents(text: str) -> list[float]:
    try:
        values = sorted({round(float(part), 6) for part in _names(text)})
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


def _count(name: str, low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f"{name} takes an integer >= {low}; got {text!r}")
        return value

    return parse


def _positive(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{name} takes a number > 0; got {text!r}")
        return value

    return parse


def add_compare(commands: argparse._SubParsersAction) -> None:
    from controllers.compare import CONTROLLERS, EVALUATION_SEEDS_FROM, SCENARIOS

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
        type=_count("--seeds", 2),
        default=16,
        help="road seeds per scenario (default 16)",
    )
    cmp.add_argument(
        "--first-seed",
        type=_count("--first-seed", EVALUATION_SEEDS_FROM),
        default=EVALUATION_SEEDS_FROM,
        help=f"first evaluation seed, >= {EVALUATION_SEEDS_FROM}",
    )
    cmp.add_argument(
        "--episode-length",
        type=_positive("--episode-length"),
        default=20.0,
        help="seconds per random-road episode (default 20; a bump runs 4 s)",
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
    cmp.add_argument("--no-shipped", action="store_true", help="leave out the shipped agents")
    cmp.add_argument(
        "--frequencies",
        type=_count("--frequencies", 0),
        default=10,
        help=f"sine frequencies of the transmissibility, log-spaced {LOWEST:g}-"
        f"{HIGHEST:g} Hz (default 10; 0 leaves it out)",
    )
    cmp.add_argument(
        "--amplitude",
        type=_positive("--amplitude"),
        default=0.002,
        help="sine road amplitude [m] of the transmissibility (default 0.002)",
    )
    cmp.add_argument(
        "--out", default="compare-results", help="output folder (default ./compare-results)"
    )
    cmp.add_argument(
        "--quick",
        action="store_true",
        help="a first look in about 30 s: 4 seeds, 4 s episodes, no transmissibility",
    )
    cmp.add_argument("--no-progress", action="store_true", help="no progress bar")
    cmp.set_defaults(run=compare)


#: Trained agents that ship with the package, one run folder each.
SHIPPED = Path(__file__).with_name("shipped")


def shipped_agents() -> list[Path]:
    """The shipped agents' run folders, if Stable-Baselines3 is installed to run them."""
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("note: the shipped agents need Stable-Baselines3 (the rl extra)", file=sys.stderr)
        return []
    return sorted(model.parent for model in SHIPPED.glob("*/model.zip"))


def compare(args: argparse.Namespace) -> int:
    from controllers import compare as bench

    try:
        if args.quick:
            args.seeds, args.episode_length, args.frequencies = 4, 4.0, 0
        scenarios = [bench.parse_scenario(s, args.episode_length) for s in _names(args.scenarios)]
        if not scenarios:
            raise ValueError("--scenarios needs at least one ROAD@SPEED")
        currents = args.currents or list(bench.PASSIVE_CURRENTS)
        chosen = {"all": list(bench.CONTROLLERS), "none": []}.get(
            args.controllers, _names(args.controllers)
        )
        policies = bench.passive_policies(currents)
        policies += bench.controller_policies(chosen, reference=not args.no_reference)
        env_kwargs = {"damper": args.damper, "vehicle": args.vehicle}
        for path in [*args.agent, *([] if args.no_shipped else shipped_agents())]:
            from agents.policy import agent_policy

            agent = agent_policy(path)
            trained = agent.parameters["env_kwargs"]
            for key in ("damper", "vehicle"):
                if trained.get(key, env_kwargs[key]) != env_kwargs[key]:
                    raise ValueError(
                        f"{path} was trained with {key}={trained[key]!r}; "
                        f"compare runs {key}={env_kwargs[key]!r}"
                    )
            policies.append(agent)
        # the environments check the damper and vehicle names: fail before the work starts
        from mr_suspension_env.envs.spec import make_config

        make_config(**env_kwargs)
    except (ValueError, TypeError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    frequencies = list(np.geomspace(LOWEST, HIGHEST, args.frequencies)) if args.frequencies else []
    if len(frequencies) == 1:
        frequencies = [LOWEST]
    steps = bench.work(scenarios, policies, seeds, frequencies)
    start = time.perf_counter()
    from tqdm import tqdm

    with tqdm(
        total=steps,
        unit=" car-steps",
        unit_scale=True,
        desc="compare",
        disable=args.no_progress,
        file=sys.stderr,
    ) as bar:
        result = bench.compare(
            scenarios,
            policies,
            seeds,
            frequencies,
            progress=bar,
            amplitude=args.amplitude,
            **env_kwargs,
        )
    result.settings = {
        "command": "mr-suspension compare " + " ".join(sys.argv[2:])
        if sys.argv[1:2] == ["compare"]
        else "mr-suspension compare",
        "damper": args.damper,
        "vehicle": args.vehicle,
        "episode_length_s": args.episode_length,
        **result.settings,
        "seconds": round(time.perf_counter() - start, 1),
    }
    paths = bench.write(result, Path(args.out))
    print(bench.text(result))
    print(
        f"took {result.settings['seconds']:.0f} s; wrote "
        + ", ".join(str(p) for p in paths.values())
    )
    return 0


TRAIN_HELP = """\
Train a Stable-Baselines3 agent on the MR quarter car with the hyper-parameters of
agents/hyperparams/<algo>.yml (rl-zoo3's format), collecting through the native vector
environment; evaluates on validation road seeds (from 900,000) during training, writes
checkpoints, TensorBoard logs and a run folder <out>/<algo>-seed<seed>/ (config.yaml,
model.zip, vecnormalize.pkl, evaluations.csv, learning_curve.png). --resume <run folder>
continues a run with its step count and normalisation statistics.
"""


def add_train(commands: argparse._SubParsersAction) -> None:
    from agents.train import ALGOS

    run = commands.add_parser(
        "train",
        help="train a Stable-Baselines3 agent",
        description=TRAIN_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    run.add_argument("--algo", choices=ALGOS, default="ppo")
    run.add_argument(
        "--timesteps",
        type=_count("--timesteps", 1),
        default=None,
        help="environment steps in all (default: n_timesteps of the file)",
    )
    run.add_argument(
        "--seed",
        type=_count("--seed", 0),
        default=0,
        help="training seed: cars seed .. seed + n_envs - 1 (default 0)",
    )
    run.add_argument(
        "--env-kwargs",
        default="{}",
        help='environment arguments as JSON, e.g. \'{"observation": "kalman"}\'',
    )
    run.add_argument("--hyperparams", default=None, help="an rl-zoo3 YAML file (default ours)")
    run.add_argument("--out", default="runs", help="folder of the run folders (default ./runs)")
    run.add_argument("--resume", default=None, metavar="RUN", help="continue this run folder")
    run.add_argument(
        "--eval-freq",
        type=_count("--eval-freq", 1),
        default=20_000,
        help="environment steps between evaluations (default 20000)",
    )
    run.add_argument(
        "--eval-cars",
        type=_count("--eval-cars", 1),
        default=16,
        help="validation roads per evaluation (default 16)",
    )
    run.add_argument("--checkpoint-freq", type=_count("--checkpoint-freq", 1), default=100_000)
    run.add_argument(
        "--save-replay-buffer",
        action="store_true",
        help="keep SAC/TD3 replay buffers with the checkpoints",
    )
    run.add_argument(
        "--threads",
        type=_count("--threads", 1),
        default=1,
        help="torch threads (default 1: faster than two on a two-core machine)",
    )
    run.add_argument("--no-progress", action="store_true")
    run.set_defaults(run=train_command)


def train_command(args: argparse.Namespace) -> int:
    try:
        from agents.train import parse_env_kwargs, train
    except ImportError as error:
        print(f"train needs Stable-Baselines3: pip install -e '.[rl]' ({error})", file=sys.stderr)
        return 2
    try:
        env_kwargs = parse_env_kwargs(args.env_kwargs)
        from mr_suspension_env.envs.spec import make_config

        make_config(**env_kwargs)  # a bad argument fails now, not after the set-up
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
    print(f"wrote {run}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mr-suspension", description="mr-suspension-env tools")
    commands = parser.add_subparsers(dest="command", required=True)
    add_compare(commands)
    add_train(commands)
    add_fit_anfis(commands)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    raise SystemExit(main())
