"""Training sweeps on Ray Tune: algorithms x training seeds x variants (x a hyper-parameter grid).

``mr-suspension sweep --algos ppo,sac --seeds 3 --variants exact,randomised --out SWEEP``
runs one trial per combination, each a normal ``mr-suspension train`` run folder
(``SWEEP/trials/<variant>/<algo>-seed<seed>[-<grid point>]``: config, model, statistics,
evaluations, curve). The variants are environment options on top of ``--env-kwargs``:
``exact`` the model as given, ``randomised`` with domain randomisation
(:mod:`mr_suspension_env.envs.randomisation`). Training seed k of a sweep is ``k *``
:data:`SEED_STRIDE`, so the cars of different seeds never share a road stream.

Ray: by default a Ray instance on this machine (started by the command, ``--cpus`` CPUs, each
trial ``--cpus-per-trial`` of them); ``--address`` joins an existing cluster instead
(``ray start --head`` on one machine, then ``--address auto`` or ``HOST:6379``; every node needs
the package installed). Each trial reports its evaluations on the validation roads to Tune as
it trains and, at its end, its comfort on the benchmark's evaluation roads of the headline
scenario (paired against 0 A). Ray Tune keeps the experiment's state in ``SWEEP/tune``:
``--resume`` restores it (``Tuner.restore``), so finished trials stay finished and the others
run; an unfinished trial continues its own run folder from its last checkpoint.

At the end (and with ``--aggregate-only``) the sweep runs ``compare`` once with every finished
trial's agent and the classical controllers on the same evaluation roads
(``SWEEP/benchmark``) and writes the aggregate over seeds
(:mod:`mr_suspension_env.benchmark.aggregate`: IQM, mean, probability of improvement, the
performance profiles) into ``SWEEP/benchmark`` too.
"""

from __future__ import annotations

import itertools
import os
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numba
import yaml

from mr_suspension_env.agents import ALGOS
from mr_suspension_env.agents.checkpoints import has_model
from mr_suspension_env.agents.config import load_hyperparams
from mr_suspension_env.agents.policy import agent_policy
from mr_suspension_env.agents.train import INTERVALS, check_budget, train
from mr_suspension_env.benchmark.aggregate import trial_folder
from mr_suspension_env.benchmark.protocol import (
    COMFORT,
    DEFLECTION,
    EVALUATION_SEEDS_FROM,
    TYRE,
    parse_scenario,
    passive_policies,
)
from mr_suspension_env.benchmark.runner import compare

#: Environment options of each variant, on top of the sweep's own.
VARIANTS: dict[str, dict[str, Any]] = {"exact": {}, "randomised": {"randomise": True}}
#: Training seed k of a sweep is k * SEED_STRIDE: its cars are seeded from there on.
SEED_STRIDE = 1000
#: The experiment's name in Ray Tune's storage (SWEEP/tune).
TUNE = "tune"


def grid_points(grid: Mapping[str, Sequence[Any]]) -> list[tuple[str, dict[str, Any]]]:
    """[(label, overrides)] of every point of a hyper-parameter grid ({name: values}); one
    unlabelled point without overrides for an empty grid."""
    if not grid:
        return [("", {})]
    names = sorted(grid)
    points = []
    for values in itertools.product(*(grid[name] for name in names)):
        label = "_".join(f"{name}={value}" for name, value in zip(names, values, strict=True))
        points.append((label, dict(zip(names, values, strict=True))))
    return points


def trials(
    algos: Sequence[str],
    seeds: int,
    variants: Sequence[str],
    grid: Mapping[str, Sequence[Any]] | None = None,
) -> list[dict[str, Any]]:
    """The trials of a sweep, each {algo, seed, variant, point, overrides}; ValueError for an
    unknown algorithm or variant, or one given twice (two trials would share a run folder)."""
    for kind, given, known in (("algorithm", algos, ALGOS), ("variant", variants, VARIANTS)):
        if not given:
            raise ValueError(f"a sweep needs at least one {kind}; choose from {list(known)}")
        unknown = [name for name in given if name not in known]
        if unknown:
            raise ValueError(f"unknown {kind}(s) {unknown}; choose from {list(known)}")
        if len(set(given)) != len(given):
            raise ValueError(f"each {kind} once, please; got {list(given)}")
    for name, values in (grid or {}).items():
        if len({str(v) for v in values}) != len(values):  # str: the trial folder's label
            raise ValueError(f"--grid {name}: each value once, please; got {list(values)}")
    out = []
    for variant, algo, (label, overrides), k in itertools.product(
        variants, algos, grid_points(grid or {}), range(seeds)
    ):
        out.append({"algo": algo, "seed": k * SEED_STRIDE, "variant": variant, "point": label,
                    "overrides": overrides})  # fmt: skip
    return out


def check_budgets(trial_list: list[dict[str, Any]], settings: dict[str, Any]) -> None:
    """Refuse, before Ray starts, a budget below one rollout of a trial's algorithm (what its
    training would refuse): each algorithm and grid point once."""
    seen = set()
    for trial in trial_list:
        key = (trial["algo"], trial["point"])
        if key in seen:
            continue
        seen.add(key)
        params = load_hyperparams(trial["algo"], settings["hyperparams"]) | trial["overrides"]
        timesteps = int(settings["timesteps"] or params["n_timesteps"])
        eval_freq = settings["eval_freq"] or INTERVALS["eval_freq"]
        check_budget(trial["algo"], params, int(params.get("n_envs", 16)), timesteps, eval_freq)


def run_trial(config: dict[str, Any]) -> None:
    """Ray Tune's function trainable: train one trial into its run folder (or continue it),
    reporting every validation evaluation, then evaluate it on the benchmark's roads."""
    from ray import tune

    trial, settings = config["trial"], config["settings"]
    _limit_threads(int(settings["cpus_per_trial"]))
    run = trial_folder(Path(settings["sweep"]), trial["variant"], trial["algo"], trial["seed"],
                       trial["point"])  # fmt: skip
    resume = None
    if (run / "config.yaml").is_file() and has_model(run):
        resume = run  # an interrupted trial: continue from its checkpoint
    elif run.exists():  # started, but nothing to continue from
        shutil.rmtree(run)
    env_kwargs = {**settings["env_kwargs"], **VARIANTS[trial["variant"]]}
    done = resume is not None and _finished(run)
    start = time.perf_counter()
    if not done:
        train(
            trial["algo"],
            settings["timesteps"],
            trial["seed"],
            env_kwargs,
            None if resume else settings["hyperparams"],  # a resume keeps the trial's own
            run.parent,
            resume,
            settings["eval_freq"],
            settings["n_eval"],
            settings["checkpoint_freq"],
            progress_bar=False,
            overrides=trial["overrides"],
            command=settings["command"],
            report=lambda row: tune.report({**row, "phase": "validation"}),
            name=run.name,
        )
    seconds = time.perf_counter() - start
    trained = yaml.safe_load((run / "config.yaml").read_text())
    steps = int(trained["timesteps_trained"])
    final = {"timesteps": steps, "phase": "benchmark", "run": str(run)}
    if not done:
        final["steps_per_second"] = steps / seconds if resume is None else float("nan")
    final |= _benchmark(run, settings)
    tune.report(final)


def _finished(run: Path) -> bool:
    """Whether the run folder holds its final files (a trial that ended before an interruption
    of the sweep was recorded): train writes ``timesteps_trained`` after them."""
    return "timesteps_trained" in yaml.safe_load((run / "config.yaml").read_text())


def _limit_threads(cpus: int) -> None:
    """Keep the trial's compiled vector environment on its share of the CPUs (numba would use
    every core of the machine, competing with the other trials)."""
    numba.set_num_threads(max(1, min(cpus, numba.config.NUMBA_NUM_THREADS)))


def _benchmark(run: Path, settings: dict[str, Any]) -> dict[str, float]:
    """The trial's agent on the headline scenario's evaluation roads: its paired change of
    each figure against 0 A, in % of 0 A's."""
    scenario = parse_scenario(settings["scenario"], settings["episode_length"])
    seeds = range(EVALUATION_SEEDS_FROM, EVALUATION_SEEDS_FROM + settings["benchmark_seeds"])
    agent = agent_policy(run)
    result = compare([scenario], [*passive_policies([0.0]), agent], list(seeds),
                     **settings["design"])  # fmt: skip
    out = {}
    for metric, key in ((COMFORT, "a_w"), (DEFLECTION, "deflection"), (TYRE, "tyre_load")):
        change, half, base = result.change(scenario.name, agent.name, metric)
        out[f"benchmark_{key}_change_pct"] = 100 * change / base
        out[f"benchmark_{key}_half_width_pct"] = 100 * half / base
    return out


def sweep(
    out: Path,
    settings: dict[str, Any],
    trial_list: list[dict[str, Any]],
    address: str | None = None,
    cpus: int | None = None,
    resume: bool = False,
    max_concurrent: int | None = None,
) -> list[dict[str, Any]]:
    """Run (or, with ``resume``, finish) the sweep's trials on Ray Tune; returns each trial's
    last result ({trial, status, metrics, error}); status "unfinished" if the sweep was
    interrupted (Ctrl-C: Ray Tune saves the experiment's state and returns) before it ended."""
    import ray
    from ray import tune

    out = out.resolve()
    path = out / TUNE
    if resume and not tune.Tuner.can_restore(str(path)):
        raise FileNotFoundError(f"--resume {out}: no Ray Tune experiment in {path}")
    if not resume and path.exists():
        raise FileExistsError(f"{out} holds a sweep: finish it with --resume or choose --out")
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if address is None:
        ray.init(num_cpus=cpus, include_dashboard=False, configure_logging=False)
    else:
        ray.init(address=address, configure_logging=False)
    try:
        trainable = tune.with_resources(run_trial, {"cpu": settings["cpus_per_trial"]})
        if resume:
            tuner = tune.Tuner.restore(str(path), trainable, resume_unfinished=True,
                                       resume_errored=True)  # fmt: skip
        else:
            out.mkdir(parents=True, exist_ok=True)
            (out / "sweep.yaml").write_text(
                yaml.safe_dump({"settings": settings, "trials": trial_list}, sort_keys=False)
            )
            tuner = tune.Tuner(
                trainable,
                param_space={"trial": tune.grid_search(trial_list), "settings": settings},
                tune_config=tune.TuneConfig(
                    max_concurrent_trials=max_concurrent,
                    reuse_actors=True,  # a trial after another skips the start of a process
                    trial_dirname_creator=lambda t: f"trial_{t.trial_id}",
                ),
                run_config=tune.RunConfig(name=TUNE, storage_path=str(out), verbose=1),
            )
        grid = tuner.fit()
    finally:
        ray.shutdown()
    results = []
    for result in grid:
        if not result.config:  # interrupted before Ray Tune started the trial
            results.append({"trial": None, "status": "unfinished", "metrics": {}, "error": None})
            continue
        finished = (result.metrics or {}).get("phase") == "benchmark"
        results.append({
            "trial": result.config["trial"],
            "status": "error" if result.error else "finished" if finished else "unfinished",
            "metrics": {k: v for k, v in (result.metrics or {}).items()
                        if isinstance(v, int | float | str)},
            "error": str(result.error) if result.error else None,
        })  # fmt: skip
    return results


def settings_of(out: Path) -> dict[str, Any]:
    """The settings a sweep was started with (its sweep.yaml)."""
    file = out / "sweep.yaml"
    if not file.is_file():
        raise FileNotFoundError(f"{out} is not a sweep folder: no {file.name}")
    try:
        return yaml.safe_load(file.read_text())["settings"]
    except (yaml.YAMLError, KeyError, TypeError) as error:
        raise ValueError(
            f"{file} is not a sweep's settings ({type(error).__name__}: {error})"
        ) from None


def print_results(results: list[dict[str, Any]]) -> None:
    for entry in results:
        trial, metrics = entry["trial"], entry["metrics"]
        if trial is None:  # a trial Ray Tune had not started
            continue
        name = trial_folder(Path(), trial["variant"], trial["algo"], trial["seed"],
                            trial["point"])  # fmt: skip
        if entry["error"]:
            print(f"{name}: ERROR {entry['error'].splitlines()[0]}", file=sys.stderr)
            continue
        if entry["status"] == "unfinished":
            print(f"{name}: unfinished", file=sys.stderr)
            continue
        rate = metrics.get("steps_per_second", float("nan"))
        a_w = metrics.get("benchmark_a_w_change_pct", float("nan"))
        # the aggregate's convention: the comfort gain, the change of a_w with its sign turned
        print(f"{name}: comfort gain {-a_w:+.2f} % (a_w {a_w:+.2f} % against 0 A on the benchmark "
              f"roads; a positive gain is more comfortable); {rate:.0f} steps/s",
              file=sys.stderr)  # fmt: skip
