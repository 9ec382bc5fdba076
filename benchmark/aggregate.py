"""Aggregates over training seeds, as RL papers now report them (rliable: Agarwal et al., "Deep
Reinforcement Learning at the Edge of the Statistical Precipice", NeurIPS 2021).

An agent's score on a random-road scenario is its comfort gain: the paired change of the
Wk-weighted RMS body acceleration against 0 A on the scenario's evaluation roads, in % of 0 A's
(positive: more comfortable). A group is one algorithm and variant over its training seeds
(the runs); the random-road scenarios are the tasks (a bump, the same road for every seed, is
not). For each group the table gives the interquartile mean (IQM) and
the mean over runs and tasks with stratified-bootstrap 95 % intervals (rliable's
``get_interval_estimates``: the runs of each task resampled), and the probability of improvement
over the best classical controller (the controller with the highest mean score; deterministic
on the same roads, so a single run); the figure holds the performance profiles (the share of
runs and tasks scoring above each threshold). The intervals cover the spread between training
seeds only: each score is itself a mean over the same evaluation roads (the controller's too),
whose own spread the benchmark's paired intervals give; one seed gives intervals of no width.

A sweep's folder lays out its trials as ``trials/<variant>/<algo>-seed<seed>[-<grid point>]``
(:func:`trial_folder`); :func:`sweep_groups` reads the groups back from it.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from mr_suspension_env.benchmark.protocol import COMFORT
from mr_suspension_env.benchmark.results import Result

#: The folder of a sweep's trials, and the figure of the performance profiles.
TRIALS, PROFILES = "trials", "aggregate_profiles.png"
#: Bootstrap replications of the IQM and the mean, of the probability of improvement (rliable
#: computes it in Python, about 2 ms a replication for 3 runs of 3 tasks) and of the profiles;
#: their seed (the table's intervals are reproducible; rliable's performance profiles take no
#: seed, so the figure's bands vary slightly between runs).
REPS, POI_REPS, PROFILE_REPS, BOOTSTRAP_SEED = 5000, 2000, 2000, 0
#: The classical controllers' kind in a Result's policies.
CONTROLLER = "controller"


def trial_folder(sweep: Path, variant: str, algo: str, seed: int, point: str = "") -> Path:
    """The run folder of one trial of a sweep."""
    return sweep / TRIALS / variant / (f"{algo}-seed{seed}" + (f"-{point}" if point else ""))


def group_name(run: Path) -> str:
    """A trial's group: ``<variant>/<algo>[-<grid point>]`` (its folder without the seed)."""
    algo, _, rest = run.name.partition("-seed")
    point = rest.partition("-")[2]
    return f"{run.parent.name}/{algo}" + (f"-{point}" if point else "")


def sweep_groups(sweep: Path) -> dict[str, list[Path]]:
    """{group: its finished trials' run folders} of the sweep at ``sweep``."""
    trials = sweep / TRIALS
    if not trials.is_dir():
        raise FileNotFoundError(
            f"{sweep} holds no trials of mr-suspension sweep (no {trials}: not a sweep, or one "
            "whose trials never started)"
        )
    groups: dict[str, list[Path]] = {}
    for run in sorted(trials.glob("*/*")):
        config = run / "config.yaml"  # train records timesteps_trained after the final files
        if config.is_file() and re.search(r"^timesteps_trained:", config.read_text(), re.M):
            groups.setdefault(group_name(run), []).append(run)
    if not groups:
        raise FileNotFoundError(f"{sweep} has no finished trial (a run folder under {trials} "
                                "whose config.yaml records timesteps_trained)")  # fmt: skip
    return groups


def tasks(result: Result) -> list:
    """The aggregate's tasks: the random-road scenarios of ``result`` (a deterministic scenario,
    one road the same for every seed, is no sample of a task's roads)."""
    return [scenario for scenario in result.scenarios if scenario.random]


def scores(result: Result, policy: str) -> np.ndarray:
    """The policy's comfort gain [%] on each task of ``result`` (shape (tasks,))."""
    gains = []
    for scenario in tasks(result):
        change, _, base = result.change(scenario.name, policy, COMFORT)
        gains.append(-100.0 * change / base)
    return np.array(gains)


def best_controller(result: Result) -> str | None:
    """The classical controller of ``result`` with the highest mean score (None: none ran)."""
    controllers = [p.name for p in result.policies if p.kind == CONTROLLER]
    if not controllers:
        return None
    return max(controllers, key=lambda name: float(np.mean(scores(result, name))))


def _interval(rly, score_dict: dict, func, state, reps: int = REPS) -> tuple[dict, dict]:
    """rliable's stratified-bootstrap point estimate and 95 % interval. rliable hands arch a
    RandomState (the intervals are reproducible), which arch 7 deprecates: its warning is
    silenced here."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "random_state is deprecated", FutureWarning)
        return rly.get_interval_estimates(score_dict, func, reps=reps, random_state=state)


def aggregate(result: Result, groups: Mapping[str, Sequence[str]]) -> dict:
    """The aggregate of each group ({group: its policies' names in ``result``, one per
    training seed}) and of the best classical controller: IQM, mean, probability of
    improvement, each with its 95 % interval, and the score matrices (runs x tasks)."""
    from rliable import library as rly
    from rliable import metrics

    matrices = {
        g: np.stack([scores(result, name) for name in names]) for g, names in groups.items()
    }
    best = best_controller(result)
    if best is not None:
        matrices[best] = scores(result, best)[None, :]
    figures = {
        "iqm": lambda x: np.array([metrics.aggregate_iqm(x)]),
        "mean": lambda x: np.array([metrics.aggregate_mean(x)]),
    }
    out: dict = {"tasks": [s.name for s in tasks(result)], "reference": best, "groups": {}}
    for group, matrix in matrices.items():
        state = np.random.RandomState(BOOTSTRAP_SEED)  # per group: whatever others there are
        single = matrix.shape[0] == 1  # one run: nothing to resample, the interval is the point
        entry: dict = {"runs": int(matrix.shape[0]), "scores": matrix.round(4).tolist()}
        for figure, func in figures.items():
            if single:
                entry[figure] = [float(func(matrix)[0])] * 3
                continue
            point, ci = _interval(rly, {group: matrix}, func, state)
            entry[figure] = [float(point[group][0]), *map(float, ci[group][:, 0])]
        if best is not None and group != best:
            if single:
                chance = float(metrics.probability_of_improvement(matrix, matrices[best]))
                entry["probability_of_improvement"] = [chance] * 3
            else:
                pair = {group: (matrix, matrices[best])}
                point, ci = _interval(rly, pair, metrics.probability_of_improvement, state,
                                      POI_REPS)  # fmt: skip
                probability = [np.ravel(point[group])[0], *np.ravel(ci[group])]
                entry["probability_of_improvement"] = [float(v) for v in probability]
        out["groups"][group] = entry
    return out


def markdown(summary: dict) -> str:
    """The aggregate table with what it shows."""
    best = summary["reference"]
    tasks = ", ".join(summary["tasks"])
    lines = [
        f"Comfort gain (a_w against 0 A, paired, % of 0 A's; higher is better) over training "
        f"seeds (runs) and scenarios (tasks: {tasks}): interquartile mean and mean with "
        f"stratified-bootstrap 95 % intervals ({REPS} replications, {POI_REPS} for the "
        "probability; rliable), and the "
        f"probability that a run of the group beats the best classical controller "
        f"({best or 'none ran'}).",
        "",
        "| group | runs | IQM | mean | P(improvement) |",
        "|---|---|---|---|---|",
    ]

    def cell(values: list[float] | None, factor: float = 1.0, unit: str = " %") -> str:
        if values is None or any(math.isnan(v) for v in values):
            return ""
        point, low, high = (factor * v for v in values)
        return f"{point:+.2f}{unit} [{low:+.2f}, {high:+.2f}]"

    for group, entry in summary["groups"].items():
        probability = entry.get("probability_of_improvement")
        chance = "" if probability is None else cell(probability, unit="").replace("+", "")
        lines.append(f"| {group} | {entry['runs']} | {cell(entry['iqm'])} | "
                     f"{cell(entry['mean'])} | {chance} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def profile_figure(summary: dict, path: Path) -> Path:
    """The performance profiles of the groups (share of runs x tasks scoring above tau)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import plot_utils

    matrices = {g: np.array(e["scores"]) for g, e in summary["groups"].items()}
    every = np.concatenate([m.ravel() for m in matrices.values()])
    taus = np.linspace(min(every.min(), 0.0), every.max(), 101)
    profiles, cis = rly.create_performance_profile(matrices, taus, reps=PROFILE_REPS)
    fig, ax = plt.subplots(figsize=(7, 4))
    plot_utils.plot_performance_profiles(
        profiles, taus, performance_profile_cis=cis, ax=ax,
        xlabel=r"comfort gain over 0 A [%] ($\tau$)",
        ylabel=r"share of runs with gain $> \tau$",
    )  # fmt: skip
    # one line per group, in order (the intervals are shaded areas beside them)
    ax.legend(ax.lines[: len(matrices)], list(matrices), loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
