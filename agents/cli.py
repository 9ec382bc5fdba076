"""The ``train`` command of ``mr-suspension``: a Stable-Baselines3 agent from the command line.

Importing this module imports neither Stable-Baselines3 nor PyYAML; running the command does.
"""

from __future__ import annotations

import argparse
import sys

from mr_suspension_env.agents import ALGOS
from mr_suspension_env.base.arguments import count
from mr_suspension_env.envs.spec import make_config

TRAIN_HELP = """\
Train a Stable-Baselines3 agent on the MR quarter car with the hyper-parameters of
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
    run.add_argument("--algo", choices=ALGOS, default="ppo")
    run.add_argument(
        "--timesteps",
        type=count("--timesteps", 1),
        default=None,
        help="environment steps in all (default: n_timesteps of the file)",
    )
    run.add_argument(
        "--seed",
        type=count("--seed", 0),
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
        type=count("--eval-freq", 1),
        default=None,
        help="environment steps between evaluations (default 20000; a resume keeps the run's)",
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
    run.add_argument("--no-progress", action="store_true")
    run.set_defaults(run=train_command)


def train_command(args: argparse.Namespace) -> int:
    try:
        from mr_suspension_env.agents.config import parse_env_kwargs
        from mr_suspension_env.agents.train import TrainingInterrupted, train
    except ImportError as error:
        print(f"train needs Stable-Baselines3: pip install -e '.[rl]' ({error})", file=sys.stderr)
        return 2
    try:
        env_kwargs = parse_env_kwargs(args.env_kwargs)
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
    except TrainingInterrupted as stop:
        print(stop, file=sys.stderr)
        return 130  # the shell's code for an interrupted command
    print(f"wrote {run}")
    return 0
