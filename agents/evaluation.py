"""Evaluation during training: the validation seeds, the benchmark's episode metrics of every
evaluation (``evaluations.csv``) and the learning curve drawn from them."""

from __future__ import annotations

import csv
import sys
from pathlib import Path
from typing import Any

import numpy as np

#: Validation seeds (evaluation during training) start here; training seeds lie below them.
VALIDATION_SEEDS_FROM = 900_000


def benchmark_eval_callback():
    """EvalCallback that also records the episode metrics of the benchmark (a_w, deflection,
    tyre load) of every evaluation and appends them to ``evaluations.csv``; ``report``, if
    given, is called with each evaluation's row (a sweep hands it to Ray Tune)."""
    from stable_baselines3.common.callbacks import EvalCallback

    class BenchmarkEval(EvalCallback):
        def __init__(self, *args: Any, csv_path: Path, report=None, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.csv_path, self.report = csv_path, report
            self._episodes: list[dict[str, Any]] = []

        def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
            super()._log_success_callback(locals_, globals_)
            if locals_["done"] and "episode_metrics" in locals_["info"]:
                self._episodes.append(locals_["info"]["episode_metrics"])

        def _on_step(self) -> bool:
            self._episodes = []
            keep_going = super()._on_step()
            if self._episodes:
                row = {"timesteps": self.num_timesteps, "mean_reward": self.last_mean_reward}
                for key in ("weighted_rms", "deflection_rms", "dynamic_tyre_load_rms"):
                    row[key] = float(np.mean([float(e[key]) for e in self._episodes]))
                    self.logger.record(f"eval/{key}", row[key])
                reward, a_w = self.last_mean_reward, row["weighted_rms"]
                print(
                    f"evaluation at {self.num_timesteps} steps: reward {reward:.1f}, "
                    f"a_w {a_w:.3f} m/s^2",
                    file=sys.stderr,
                )
                new = not self.csv_path.exists()
                with self.csv_path.open("a", newline="") as handle:
                    writer = csv.DictWriter(handle, fieldnames=list(row))
                    if new:
                        writer.writeheader()
                    writer.writerow(row)
                if self.report is not None:
                    self.report(row)
            return keep_going

    return BenchmarkEval


def learning_curve(run: Path) -> Path | None:
    """Plot the evaluation reward and a_w of ``run/evaluations.csv`` against steps."""
    path = run / "evaluations.csv"
    if not path.exists():
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    steps = [int(r["timesteps"]) for r in rows]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    top.plot(steps, [float(r["mean_reward"]) for r in rows], marker=".")
    top.set_ylabel("evaluation reward per episode")
    bottom.plot(steps, [float(r["weighted_rms"]) for r in rows], marker=".", color="C1")
    bottom.set_ylabel("Wk-weighted RMS body\nacceleration [m/s²]")
    bottom.set_xlabel("environment steps")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    top.set_title(f"{run.name}: evaluation on validation seeds from {VALIDATION_SEEDS_FROM}")
    fig.tight_layout()
    fig.savefig(run / "learning_curve.png", dpi=120)
    plt.close(fig)
    return run / "learning_curve.png"
