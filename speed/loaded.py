"""Wall and CPU time of a command on a quiet machine and beside busy loops.

    python -m speed.loaded [--busy 4] [--repeats 1] [-- COMMAND ...]

A loaded machine here is ``busy`` processes running ``while True: pass`` (by default twice
the cores: other users' work that wants every core). The command (by default
``mr-suspension compare --quick`` into a temporary folder) runs in a fresh process, idle and
then loaded, and its wall time and CPU time (user + system of the process and its children)
are printed with their ratios. The busy loops are started and ended by their own process ids.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

#: A process that wants one core all the time.
BUSY_LOOP = (sys.executable, "-c", "while True: pass")


@contextmanager
def busy_loops(count: int) -> Iterator[None]:
    """``count`` busy-loop processes for the duration of the block."""
    loops = [subprocess.Popen(BUSY_LOOP) for _ in range(count)]
    try:
        time.sleep(0.5)  # let the scheduler see them
        yield
    finally:
        for loop in loops:
            loop.kill()
            loop.wait()


def timed(command: Sequence[str], env: dict[str, str] | None = None) -> dict[str, float]:
    """Wall time [s] and CPU time [s] (user + system, the process and its children) of one
    run of ``command``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, env=env, capture_output=True, check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall [s]": wall, "cpu [s]": cpu}


def quiet_and_loaded(
    command: Sequence[str], busy: int, repeats: int = 1, env: dict[str, str] | None = None
) -> dict:
    """The command's wall and CPU time idle and beside ``busy`` busy loops (medians of
    ``repeats`` runs each, after one warm-up run that fills the kernel cache), and the
    loaded / idle ratios."""
    subprocess.run(command, env=env, capture_output=True, check=True)  # warm the cache
    idle = [timed(command, env) for _ in range(repeats)]
    with busy_loops(busy):
        loaded = [timed(command, env) for _ in range(repeats)]
    out: dict = {"busy loops": busy, "cores": os.cpu_count()}
    for name, runs in (("idle", idle), ("loaded", loaded)):
        out[name] = {key: statistics.median(run[key] for run in runs) for key in runs[0]}
    out["loaded / idle wall"] = out["loaded"]["wall [s]"] / out["idle"]["wall [s]"]
    out["loaded / idle cpu"] = out["loaded"]["cpu [s]"] / out["idle"]["cpu [s]"]
    return out


def compare_command(folder: str, quick: bool = True) -> list[str]:
    """``mr-suspension compare`` (``--quick``) into ``folder``/out, in a fresh interpreter."""
    return [sys.executable, "-m", "mr_suspension_env.cli", "compare", "--out",
            os.path.join(folder, "out"), *(["--quick"] if quick else [])]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--busy", type=int, default=2 * (os.cpu_count() or 1),
                        help="busy-loop processes beside the loaded run (default: twice the "
                        "cores)")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=1, help="runs of each kind (default 1)")
    parser.add_argument(
        "command", nargs="*", help="the command to time (default: mr-suspension compare --quick)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        command = args.command or compare_command(folder)
        print(json.dumps(quiet_and_loaded(command, args.busy, args.repeats), indent=1))


if __name__ == "__main__":
    main()
