"""The ``mr-suspension`` command: ``compare`` (the benchmark,
:mod:`mr_suspension_env.benchmark.cli`), ``bound`` (the clairvoyant bound), ``train`` (a
Stable-Baselines3 agent) and ``sweep`` (agents over seeds on Ray Tune,
:mod:`mr_suspension_env.agents.cli`) and ``fit-anfis`` (a damper model, here).

    mr-suspension fit-anfis data.csv --out model.json [--mfs 5,6,3] [--epochs 3500]

``fit-anfis`` trains an ANFIS damper model on damper test data (columns: see
:mod:`mr_suspension_env.dampers.anfis_training`) and writes a parameter file that
``AnfisDamper.from_file`` loads and ``gym.make("MRQuarterCar-v0", damper=...)`` uses. It needs
torch (``pip install torch==2.13.0`` or the ``rl`` extra).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from mr_suspension_env.agents.cli import add_sweep, add_train
from mr_suspension_env.agents.imitation_cli import add_imitate
from mr_suspension_env.base.arguments import count
from mr_suspension_env.base.version import package_version
from mr_suspension_env.benchmark.bound_cli import add_bound
from mr_suspension_env.benchmark.cli import add_compare


def _mf_counts(text: str) -> tuple[int, ...]:
    try:
        counts = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--mfs takes comma-separated integers, e.g. 5,6,3; got {text!r}"
        ) from None
    if len(counts) != 3 or min(counts) < 1:
        raise argparse.ArgumentTypeError(
            f"--mfs needs three positive counts (displacement, velocity, current); got {text!r}"
        )
    return counts


FIT_HELP = """\
Train an ANFIS damper model on damper test data and write a parameter file that
AnfisDamper.from_file loads and gym.make("MRQuarterCar-v0", damper=FILE) uses. The CSV's
columns: time [s], displacement_mm or displacement_m, optionally velocity_mm_s or
velocity_m_s, current_a, force_kn or force_n, optionally test (docs/dampers.md). Needs
torch (pip install torch==2.13.0, or the rl extra).
"""


def add_fit_anfis(commands: argparse._SubParsersAction) -> None:
    """Add the ``fit-anfis`` command to a sub-command parser."""
    fit = commands.add_parser("fit-anfis", help="train an ANFIS damper model on test data",
                              description=FIT_HELP,
                              formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    fit.add_argument("data", help="CSV of damper test data, or 'sample': the package's sample "
                     "(the paper's protocol on its published network, 4,500 rows)")  # fmt: skip
    fit.add_argument("--out", required=True, help="parameter file to write (JSON)")
    fit.add_argument("--mfs", type=_mf_counts, default=(5, 6, 3),
                     help="membership functions of displacement, velocity and current "
                          "(default 5,6,3: the paper's)")  # fmt: skip
    fit.add_argument("--epochs", type=count("--epochs", 1), default=3500,
                     help="training epochs (default 3500)")  # fmt: skip
    fit.add_argument("--method", choices=("hybrid", "gradient"), default="hybrid",
                     help="hybrid: least squares for the consequents, Adam for the "
                          "memberships (Jang's rule); gradient: Adam for all (default "
                          "hybrid)")  # fmt: skip
    fit.add_argument("--learning-rate", type=float, default=0.01,
                     help="Adam's step size (default 0.01)")  # fmt: skip
    fit.add_argument("--seed", type=int, default=0, help="torch's seed: the initial "
                     "consequents of the gradient method (default 0)")  # fmt: skip
    fit.add_argument("--velocity-cutoff", type=float, default=10.0,
                     help="low-pass cutoff [Hz] when the velocity is differentiated from the "
                          "displacement (a CSV without a velocity column; default 10)")  # fmt: skip
    fit.add_argument("--quiet", action="store_true", help="no progress lines")
    fit.set_defaults(run=fit_anfis)


def build_parser() -> argparse.ArgumentParser:
    """The ``mr-suspension`` command's parser, every sub-command on it."""
    parser = argparse.ArgumentParser(prog="mr-suspension", description="mr-suspension-env tools")
    parser.add_argument("--version", action="version", help="the package version and exit",
                        version=f"mr-suspension-env {package_version()}")  # fmt: skip
    commands = parser.add_subparsers(dest="command", title="commands", metavar="COMMAND")
    add_compare(commands)
    add_bound(commands)
    add_train(commands)
    add_sweep(commands)
    add_imitate(commands)
    add_fit_anfis(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``mr-suspension`` command with ``argv`` (default: the process's arguments)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # no command: say which there are
        parser.print_help(sys.stderr)
        return 2
    try:
        return args.run(args)
    except (ValueError, FloatingPointError) as error:
        # what a command did not catch before its work began (a damper that fails mid-ride,
        # a file that turns out damaged): one line; the environment variable shows where
        if os.environ.get("MR_SUSPENSION_TRACEBACK"):
            raise
        print(f"error: {error} (MR_SUSPENSION_TRACEBACK=1 shows where)", file=sys.stderr)
        return 1


def fit_anfis(args: argparse.Namespace) -> int:
    try:
        from mr_suspension_env.dampers import anfis_training
    except ImportError as error:  # torch missing
        print(f"fit-anfis needs torch: pip install torch==2.13.0 ({error})", file=sys.stderr)
        return 2
    path = Path(str(anfis_training.SAMPLE_DATA)) if args.data == "sample" else args.data
    try:
        data = anfis_training.read_test_data(path, args.velocity_cutoff)
    except anfis_training.DamperDataError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2

    start = time.perf_counter()

    def report(epoch: int, rmse: float) -> None:
        """A progress line: epochs done, RMSE, time left at the rate so far."""
        if args.quiet:
            return
        done = epoch + 1
        left = (time.perf_counter() - start) / done * (args.epochs - done)
        end = "\n" if done == args.epochs else ""
        print(f"\repoch {done:5d}/{args.epochs}  RMSE {rmse:.5f} kN  {left:5.0f} s left",
              end=end, flush=True)  # fmt: skip

    try:
        damper, result = anfis_training.fit_damper(
            data,
            args.out,
            mf_counts=args.mfs,
            epochs=args.epochs,
            method=args.method,
            learning_rate=args.learning_rate,
            seed=args.seed,
            callback=report,
        )
    except anfis_training.DamperDataError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    margin = damper.passivity_margin()
    print(
        f"wrote {args.out}: {damper.network.n_rules} rules, final RMSE {result.rmse[-1]:.5f} kN, "
        f"{result.epochs_per_second:.1f} epochs/s; training ring {damper.domain}; "
        f"passivity margin {margin:.0f} N s/m"
    )
    if margin <= 0:
        print(
            "warning: the fitted network has F(d, v) <= F(d, -v) somewhere on its training ring, "
            "so some constant-current cycles would inject energy; train longer, use fewer MFs "
            "or more data before simulating with it",
            file=sys.stderr,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
