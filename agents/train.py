"""Train Stable-Baselines3 agents (PPO, SAC, TD3) on the MR quarter car.

``mr-suspension train --algo ppo`` reads the algorithm's hyper-parameters from
``agents/hyperparams/<algo>.yml`` (rl-zoo3's format, so rl-zoo3 can use the same file), collects
experience through :class:`mr_suspension_env.agents.vec_env.NativeVecEnv` (all cars in one
compiled vector environment), normalises observations (and, where the file says so, rewards)
with ``VecNormalize``, evaluates on held-out road seeds during training, and writes a run folder:

    <out>/<algo>-seed<seed>/
        config.yaml           the resolved configuration: algorithm, hyper-parameters,
                              environment arguments, seeds, versions, the command
        model.zip             the final model; vecnormalize.pkl its normalisation statistics
        best_model.zip        the model with the best evaluation reward so far
        checkpoints/          rl_model_<steps>_steps.zip and its vecnormalize statistics
        evaluations.csv       every evaluation: steps, mean reward, Wk-weighted RMS body
                              acceleration, RMS deflection and RMS dynamic tyre load
        learning_curve.png    the evaluation reward and a_w against steps
        tb/                   TensorBoard logs (``tensorboard --logdir <run>/tb``)

Seeds (see :mod:`mr_suspension_env.benchmark.protocol`): the training cars are seeded
``seed .. seed + n_envs - 1`` and continue their own random streams from episode to episode;
evaluation during training uses the validation seeds from 900,000
(:data:`~mr_suspension_env.agents.evaluation.VALIDATION_SEEDS_FROM`); the benchmark's
evaluation seeds start at 1,000,000. Training seeds must lie below the validation seeds.

``--resume <run>`` continues a run from its latest checkpoint (or its final model) with the
step count, the normalisation statistics and, for SAC and TD3, the replay buffer if it was
saved (``--save-replay-buffer``; without it the buffer starts empty and the run says so).
"""

from __future__ import annotations

import contextlib
import platform
import signal
import sys
import threading
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mr_suspension_env.agents.checkpoints import (
    has_model,
    latest_checkpoint,
    load_model,
    save_checkpoint,
)
from mr_suspension_env.agents.config import (
    action_noise,
    load_hyperparams,
    normalize_options,
    read_expression,
    read_schedules,
)
from mr_suspension_env.agents.evaluation import (
    VALIDATION_SEEDS_FROM,
    benchmark_eval_callback,
    learning_curve,
)
from mr_suspension_env.agents.resume import check_unchanged, resumed_config
from mr_suspension_env.fingerprint import provenance


def algorithm_class(algo: str):
    from stable_baselines3 import PPO, SAC, TD3

    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    if algo not in classes:
        raise ValueError(f"unknown algorithm {algo!r}; choose from {list(classes)}")
    return classes[algo]


def check_training_seeds(seed: int, n_envs: int) -> None:
    """ValueError unless the cars' seeds ``seed .. seed + n_envs - 1`` lie below the
    validation seeds."""
    if not (0 <= seed and seed + n_envs <= VALIDATION_SEEDS_FROM):
        raise ValueError(
            f"training seeds {seed}..{seed + n_envs - 1} must lie in [0, {VALIDATION_SEEDS_FROM})"
        )


def make_envs(
    n_envs: int,
    seed: int,
    env_kwargs: Mapping[str, Any],
    normalize: dict[str, Any] | None,
    n_eval: int,
    stats: Path | None = None,
):
    """The training and the evaluation environment: VecMonitor over NativeVecEnv, and
    VecNormalize if ``normalize`` (loaded from ``stats`` when resuming)."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from mr_suspension_env.agents.vec_env import NativeVecEnv

    check_training_seeds(seed, n_envs)
    train = NativeVecEnv(n_envs, **env_kwargs)
    train.seed(seed)
    train = VecMonitor(train)
    seeds = list(range(VALIDATION_SEEDS_FROM, VALIDATION_SEEDS_FROM + n_eval))
    evaluation = VecMonitor(NativeVecEnv(n_eval, fixed_seeds=seeds, **env_kwargs))
    if normalize is not None:
        if stats is not None and stats.exists():
            train = VecNormalize.load(str(stats), train)
            train.training = True
        else:
            train = VecNormalize(train, **normalize)
        evaluation = VecNormalize(
            evaluation,
            training=False,
            norm_reward=False,
            **{k: v for k, v in normalize.items() if k in ("norm_obs", "clip_obs", "epsilon")},
        )
    return train, evaluation


def train(
    algo: str,
    timesteps: int | None = None,
    seed: int | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    hyperparams: str | Path | None = None,
    out: str | Path = "runs",
    resume: str | Path | None = None,
    eval_freq: int | None = None,
    n_eval: int = 16,
    checkpoint_freq: int | None = None,
    progress_bar: bool = True,
    save_replay_buffer: bool = False,
    overrides: Mapping[str, Any] | None = None,
    command: str = "",
    threads: int | None = 1,
    report: Callable[[dict[str, float]], None] | None = None,
    name: str | None = None,
) -> Path:
    """Train (or, with ``resume``, continue) an agent and return its run folder.
    ``eval_freq`` and ``checkpoint_freq`` count environment steps (all cars; by default
    :data:`INTERVALS`, or for a resume the run's own);
    ``overrides`` replace hyper-parameters of the file (e.g. a tiny ``policy_kwargs``).
    ``threads`` is torch's thread count (rl-zoo3's ``--num-threads``; None leaves torch's
    default): one thread, the default, trains PPO's 64x64 networks faster on a two-core
    machine than two, whose threads compete with the compiled vector environment's.
    ``report`` is called with every evaluation's row of evaluations.csv; ``name`` is the run
    folder's name under ``out`` (default ``<algo>-seed<seed>``).

    A resume continues the run as it was begun: its seed, environment and hyper-parameters
    are the run's: a ``seed`` or ``env_kwargs`` that differs from the run's, any
    ``hyperparams`` file, and a run trained on another engine's fingerprint are refused (None,
    the default, takes the run's); ``timesteps`` is the new total budget, which may not be
    below the steps already trained. The seed of a new run defaults to 0."""
    import torch

    if threads is not None:
        torch.set_num_threads(threads)
    intervals, requested = dict(INTERVALS), timesteps
    if resume is not None:
        run, config = Path(resume), resumed_config(Path(resume), algo)
        check_unchanged(run, config, seed, env_kwargs, hyperparams)
        params = dict(config["hyperparams"])
        params["policy_kwargs"] = read_expression("policy_kwargs", params.get("policy_kwargs"))
        env_kwargs, seed = config["env_kwargs"], config["seed"]
        timesteps = int(timesteps or config["timesteps"])
        intervals |= {key: config[key] for key in INTERVALS if key in config}
    else:
        seed = 0 if seed is None else seed
        params = load_hyperparams(algo, hyperparams) | dict(overrides or {})
        timesteps = int(timesteps or params["n_timesteps"])
        env_kwargs = dict(env_kwargs or {})
        run = Path(out) / (name or f"{algo}-seed{seed}")
        if (run / "config.yaml").exists() and has_model(run):
            raise FileExistsError(f"{run} exists: resume it with --resume {run} or choose --out")
    eval_freq = intervals["eval_freq"] if eval_freq is None else eval_freq
    checkpoint_freq = intervals["checkpoint_freq"] if checkpoint_freq is None else checkpoint_freq
    n_envs = int(params.pop("n_envs", 16))
    params.pop("n_timesteps", None)
    check_budget(algo, params, n_envs, timesteps, eval_freq)
    check_training_seeds(seed, n_envs)  # before the run folder exists
    policy = params.pop("policy", "MlpPolicy")
    normalize = normalize_options(params.pop("normalize", None))
    noise = action_noise(params)
    saved = {
        "algo": algo,
        "timesteps": timesteps,
        "seed": seed,
        "env_kwargs": env_kwargs,
        "hyperparams": {
            **params,
            "n_envs": n_envs,
            "policy": policy,
            "normalize": normalize,
            "policy_kwargs": repr(params.get("policy_kwargs")),
        },
        "training_seeds": [seed, seed + n_envs - 1],
        "validation_seeds": [VALIDATION_SEEDS_FROM, VALIDATION_SEEDS_FROM + n_eval - 1],
        "eval_freq": eval_freq,
        "checkpoint_freq": checkpoint_freq,
        "versions": _versions(),
        **provenance(env_kwargs.get("car", "quarter")),
        "command": command,
    }
    run.mkdir(parents=True, exist_ok=True)
    checkpoint = latest_checkpoint(run) if resume is not None else (None, None, None)
    if checkpoint[0] is not None and normalize is not None and checkpoint[1] is None:
        raise FileNotFoundError(
            f"{checkpoint[0]} has no normalisation statistics beside it: resuming would start "
            "them afresh and train on differently scaled observations"
        )
    train_env, eval_env = make_envs(n_envs, seed, env_kwargs, normalize, n_eval, checkpoint[1])
    model = _model(algo, policy, params, train_env, seed, run, checkpoint, noise)
    if resume is not None and requested is not None and requested < model.num_timesteps:
        train_env.close()
        eval_env.close()
        raise ValueError(f"{run} has trained {model.num_timesteps} steps: --timesteps is the "
                         f"run's total budget, and {requested} is below it (give at least "
                         f"{model.num_timesteps})")  # fmt: skip
    if resume is None:
        (run / "config.yaml").write_text(yaml.safe_dump(saved, sort_keys=False))
    else:
        _record_resume(run, command, int(model.num_timesteps), timesteps)
    callbacks = _callbacks(run, eval_env, train_env.num_envs, eval_freq, n_eval, checkpoint_freq,
                           save_replay_buffer, report)  # fmt: skip
    try:
        _learn(model, timesteps, callbacks, progress_bar, resume is None, algo, run)
    finally:
        train_env.close()
        eval_env.close()
    return run


def check_budget(algo: str, params: dict[str, Any], n_envs: int, timesteps: int,
                  eval_freq: int) -> None:  # fmt: skip
    """A budget under one rollout is refused; an evaluation interval beyond it is reported.
    PPO learns in whole rollouts (n_steps per car), SAC and TD3 in steps of all cars."""
    per_car = int(params.get("n_steps", 2048)) if algo == "ppo" else 1
    if timesteps < n_envs * per_car:
        raise ValueError(
            f"--timesteps {timesteps} is less than one rollout of {algo}: {n_envs * per_car} "
            f"steps ({n_envs} cars x {per_car})"
        )
    if eval_freq > timesteps:
        print(f"note: --eval-freq {eval_freq} exceeds the budget of {timesteps} steps: no "
              "evaluation, so no evaluations.csv, learning_curve.png or best_model.zip",
              file=sys.stderr)  # fmt: skip


def _record_resume(run: Path, command: str, start: int, timesteps: int) -> None:
    """Add a resume to the run's configuration (which otherwise stays the first run's)."""
    config = yaml.safe_load((run / "config.yaml").read_text())
    config["timesteps"] = timesteps
    config.setdefault("resumes", []).append(
        {"command": command, "from_steps": start, "to_steps": timesteps}
    )
    (run / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))


def _learn(model, timesteps, callbacks, progress_bar, new, algo, run: Path) -> None:
    """Train ``model`` up to ``timesteps`` and save it; on Ctrl-C or SIGTERM save a checkpoint
    at the steps reached and raise :class:`TrainingInterrupted`."""
    remaining = timesteps - model.num_timesteps
    if remaining > 0:
        try:
            with _interrupt_on_sigterm():
                model.learn(
                    remaining,
                    callback=callbacks,
                    progress_bar=progress_bar and _has_progress_bar(),
                    reset_num_timesteps=new,
                    tb_log_name=algo,
                )
        except KeyboardInterrupt:  # keep what was trained, then stop
            saved_at = save_checkpoint(model, run)
            raise TrainingInterrupted(
                f"interrupted at {model.num_timesteps} steps; saved {saved_at}: resume with "
                f"--resume {run}"
            ) from None
    _save(model, run)


def _model(algo, policy, params, train_env, seed, run, checkpoint, noise):
    """A new model of ``algo``, or the checkpoint's (model, statistics, replay buffer) loaded."""
    cls = algorithm_class(algo)
    tensorboard = str(run / "tb") if _has_tensorboard() else None
    model_path, _, buffer = checkpoint
    if model_path is None:
        if noise is not None:
            params["action_noise"] = noise
        return cls(policy, train_env, seed=seed, verbose=0, tensorboard_log=tensorboard,
                   device="cpu", **read_schedules(params))  # fmt: skip
    model = load_model(cls, model_path, hint="; it is damaged: delete it to resume from an "
                       "earlier checkpoint", env=train_env, tensorboard_log=tensorboard,
                       device="cpu")  # fmt: skip
    if buffer is not None:
        model.load_replay_buffer(buffer)
    elif algo != "ppo":
        print(f"resuming {run} without a saved replay buffer: it starts empty", file=sys.stderr)
    return model


def _callbacks(run, eval_env, cars, eval_freq, n_eval, checkpoint_freq, save_replay_buffer,
               report=None):  # fmt: skip
    """The evaluation on the validation roads and the checkpoints, every ``eval_freq`` and
    ``checkpoint_freq`` environment steps (callbacks count vector steps: ``cars`` cars each)."""
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    evaluation = benchmark_eval_callback()(
        eval_env,
        n_eval_episodes=n_eval,
        eval_freq=max(1, eval_freq // cars),
        best_model_save_path=str(run),
        log_path=str(run),
        deterministic=True,
        verbose=0,
        csv_path=run / "evaluations.csv",
        report=report,
    )
    checkpoints = CheckpointCallback(
        max(1, checkpoint_freq // cars),
        str(run / "checkpoints"),
        save_vecnormalize=True,
        save_replay_buffer=save_replay_buffer,
    )
    return CallbackList([evaluation, checkpoints])


#: Environment steps between evaluations and between checkpoints, unless given.
INTERVALS = {"eval_freq": 20_000, "checkpoint_freq": 100_000}


class TrainingInterrupted(KeyboardInterrupt):
    """Training stopped by Ctrl-C or SIGTERM after saving a checkpoint (the message says
    where)."""


@contextlib.contextmanager
def _interrupt_on_sigterm():
    """SIGTERM raises KeyboardInterrupt, as Ctrl-C does, while the block runs (in the main
    thread; elsewhere signals cannot be handled and nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    before = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


def _save(model, run: Path) -> None:
    """The final model, its normalisation statistics and the learning curve; then the steps it
    trained, which a rollout may take past the budget, into the configuration: last, so that
    ``timesteps_trained`` marks a run whose final files are all written."""
    model.save(run / "model.zip")
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        normalizer.save(str(run / "vecnormalize.pkl"))
    learning_curve(run)
    config = yaml.safe_load((run / "config.yaml").read_text())
    config["timesteps_trained"] = int(model.num_timesteps)
    (run / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))


def _has_tensorboard() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True


def _has_progress_bar() -> bool:
    try:
        import rich  # noqa: F401
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


def _versions() -> dict[str, str]:  # the libraries'; the package's is in provenance()
    import gymnasium
    import stable_baselines3
    import torch

    return {
        "python": platform.python_version(),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": str(torch.__version__),
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
    }


__all__ = ["TrainingInterrupted", "algorithm_class", "check_budget", "make_envs", "train"]
