"""The ``imitate`` command of ``mr-suspension``: behaviour cloning of the nonlinear MPC
(:mod:`mr_suspension_env.agents.imitation`). Importing this module imports neither
Stable-Baselines3, torch nor PyYAML; running the command does.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mr_suspension_env.base.arguments import count

IMITATE_HELP = """\
Teach a Stable-Baselines3 PPO policy the nonlinear MPC's commands by behaviour cloning: the
NMPC (its defaults, the Kalman estimate and the preview sensor) drives --roads training roads
of ISO 8608 class C at 20 m/s; the policy (observation kalman-wk with the preview sensor) is
fitted to its actions; every --eval-every epochs it drives validation roads (seeds from
900,000). Writes a run folder of mr-suspension train's layout (config.yaml, model.zip,
vecnormalize.pkl, evaluations.csv, learning_curve.png) that compare --preview --agent runs.
"""


def add_imitate(commands: argparse._SubParsersAction) -> None:
    run = commands.add_parser(
        "imitate", help="a policy that learns from the NMPC (behaviour cloning)",
        description=IMITATE_HELP,
    )  # fmt: skip
    run.add_argument("--roads", type=count("--roads", 1), default=64,
                     help="training roads the NMPC drives, 20 s each (default 64)")  # fmt: skip
    run.add_argument("--seed", type=count("--seed", 0), default=0,
                     help="the first training road's seed (default 0)")  # fmt: skip
    run.add_argument("--epochs", type=count("--epochs", 1), default=60,
                     help="passes over the demonstrations (default 60)")  # fmt: skip
    run.add_argument("--eval-every", type=count("--eval-every", 1), default=10,
                     help="epochs between validation runs (default 10)")  # fmt: skip
    run.add_argument("--threads", type=count("--threads", 1), default=1,
                     help="torch threads (default 1: the network is small)")  # fmt: skip
    run.add_argument("--out", type=Path, default=Path("runs/nmpc-imitation"),
                     help="the run folder (default runs/nmpc-imitation)")  # fmt: skip
    run.set_defaults(run=imitate_command)


def imitate_command(args: argparse.Namespace) -> int:
    try:
        import torch

        from mr_suspension_env.agents.imitation import imitate
    except ImportError as error:
        print(f"imitate needs Stable-Baselines3: pip install -e '.[rl]' ({error})", file=sys.stderr)
        return 2
    torch.set_num_threads(args.threads)
    try:
        run = imitate(args.out, roads=args.roads, seed=args.seed, epochs=args.epochs,
                      eval_every=args.eval_every)  # fmt: skip
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {run}")
    return 0
