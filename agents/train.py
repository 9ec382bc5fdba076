"""Train Stable-Baselines3 agents (PPO, SAC, TD3) on the MR quarter car.

``mr-suspension train --algo ppo`` reads the algorithm's hyper-parameters from
``agents/hyperparams/<algo>.yml`` (rl-zoo3's format, so rl-zoo3 can use the same file), collects
experience through :class:`agents.vec_env.NativeVecEnv` (all cars in one compiled vector
environment), normalises observations (and, where the file says so, rewards) with
``VecNormalize``, evaluates on held-out road seeds during training, and writes a run folder:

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
evaluation during training uses the validation seeds from :data:`VALIDATION_SEEDS_FROM`
(900,000); the benchmark's evaluation seeds start at 1,000,000. Training seeds must lie below
the validation seeds.

``--resume <run>`` continues a run from its latest checkpoint (or its final model) with the
step count, the normalisation statistics and, for SAC and TD3, the replay buffer if it was
saved (``--save-replay-buffer``; without it the buffer starts empty and the run says so).
"""

from __future__ import annotations

import csv
import json
import platform
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mr_suspension_env.agents import ALGOS

#: The environment id that the hyper-parameter files are keyed on.
ENV_ID = "MRQuarterCar-v0"
#: Validation seeds (evaluation during training) start here; training seeds lie below them.
VALIDATION_SEEDS_FROM = 900_000
HYPERPARAMS = Path(__file__).with_name("hyperparams")


def _algorithm(algo: str):
    from stable_baselines3 import PPO, SAC, TD3

    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    if algo not in classes:
        raise ValueError(f"unknown algorithm {algo!r}; choose from {list(classes)}")
    return classes[algo]


def _expression(name: str, text: Any) -> Any:
    """A hyper-parameter that rl-zoo3 writes as Python text (``"dict(net_arch=[64, 64])"``):
    evaluated with ``dict`` and ``torch.nn`` only, as rl-zoo3 does."""
    if not isinstance(text, str):
        return text
    import torch

    try:
        return eval(text, {"__builtins__": {}, "dict": dict, "nn": torch.nn}, {})
    except Exception as error:  # the file's text, reported with its key
        raise ValueError(f"hyper-parameter {name}: cannot read {text!r} ({error})") from None


def linear_schedule(initial: float):
    """rl-zoo3's ``lin_<value>``: the value falls linearly from ``initial`` to 0 over the run
    (SB3 calls a schedule with the remaining share of the run, 1 at the start)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def read_schedules(params: dict[str, Any]) -> dict[str, Any]:
    """``learning_rate`` and ``clip_range`` written ``lin_<value>`` as linear schedules."""
    out = dict(params)
    for key in ("learning_rate", "clip_range"):
        value = out.get(key)
        if isinstance(value, str) and value.startswith("lin_"):
            try:
                out[key] = linear_schedule(float(value[4:]))
            except ValueError:
                raise ValueError(f"hyper-parameter {key}: cannot read {value!r}") from None
    return out


def load_hyperparams(algo: str, path: str | Path | None = None) -> dict[str, Any]:
    """The hyper-parameters of ``algo`` for :data:`ENV_ID` from an rl-zoo3 YAML file (default
    ``agents/hyperparams/<algo>.yml``), with ``normalize`` and ``policy_kwargs`` read
    (``lin_<value>`` schedules stay text here; :func:`read_schedules` makes them functions)."""
    path = Path(path) if path is not None else HYPERPARAMS / f"{algo}.yml"
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"cannot read the hyper-parameter file {path}: {error}") from None
    if not isinstance(document, dict) or ENV_ID not in document:
        raise ValueError(f"{path} has no entry {ENV_ID!r} (rl-zoo3's format: one per env id)")
    params = dict(document[ENV_ID])
    for key in ("normalize", "policy_kwargs"):
        if key in params:
            params[key] = _expression(key, params[key])
    return params


def _normalize_options(value: Any) -> dict[str, Any] | None:
    if value in (None, False):
        return None
    if value is True:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    raise ValueError(f"normalize must be true, false or a dict; got {value!r}")


def _action_noise(params: dict[str, Any]):
    from stable_baselines3.common.noise import NormalActionNoise

    kind, std = params.pop("noise_type", None), params.pop("noise_std", None)
    if kind is None:
        return None
    if kind != "normal":
        raise ValueError(f"noise_type {kind!r} is not supported here; use 'normal'")
    return NormalActionNoise(np.zeros(1), np.full(1, float(std)))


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
    from mr_suspension_env.agents.vec_env import NativeVecEnv
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    if not (0 <= seed and seed + n_envs <= VALIDATION_SEEDS_FROM):
        raise ValueError(
            f"training seeds {seed}..{seed + n_envs - 1} must lie in [0, {VALIDATION_SEEDS_FROM})"
        )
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


def _benchmark_eval_callback():
    """EvalCallback that also records the episode metrics of the benchmark (a_w, deflection,
    tyre load) of every evaluation and appends them to ``evaluations.csv``."""
    from stable_baselines3.common.callbacks import EvalCallback

    class BenchmarkEval(EvalCallback):
        def __init__(self, *args: Any, csv_path: Path, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.csv_path = csv_path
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
            return keep_going

    return BenchmarkEval


def _latest_checkpoint(run: Path) -> tuple[Path, Path | None, Path | None]:
    """The newest model of a run and its normalisation statistics and replay buffer."""
    checkpoints = sorted(
        (run / "checkpoints").glob("rl_model_*_steps.zip"),
        key=lambda p: int(re.findall(r"_(\d+)_steps", p.name)[0]),
    )
    if checkpoints:
        model = checkpoints[-1]
        steps = re.findall(r"_(\d+)_steps", model.name)[0]
        stats = run / "checkpoints" / f"rl_model_vecnormalize_{steps}_steps.pkl"
        buffer = run / "checkpoints" / f"rl_model_replay_buffer_{steps}_steps.pkl"
    else:
        model, stats, buffer = run / "model.zip", run / "vecnormalize.pkl", None
    if not model.exists():
        raise FileNotFoundError(f"{run} holds no checkpoint and no model.zip to resume from")
    return model, stats if stats.exists() else None, buffer if buffer and buffer.exists() else None


def train(
    algo: str,
    timesteps: int | None = None,
    seed: int = 0,
    env_kwargs: Mapping[str, Any] | None = None,
    hyperparams: str | Path | None = None,
    out: str | Path = "runs",
    resume: str | Path | None = None,
    eval_freq: int = 20_000,
    n_eval: int = 16,
    checkpoint_freq: int = 100_000,
    progress_bar: bool = True,
    save_replay_buffer: bool = False,
    overrides: Mapping[str, Any] | None = None,
    command: str = "",
    threads: int | None = 1,
) -> Path:
    """Train (or, with ``resume``, continue) an agent and return its run folder.
    ``eval_freq`` and ``checkpoint_freq`` count environment steps (all cars);
    ``overrides`` replace hyper-parameters of the file (e.g. a tiny ``policy_kwargs``).
    ``threads`` is torch's thread count (rl-zoo3's ``--num-threads``; None leaves torch's
    default): one thread, the default, trains PPO's 64x64 networks faster on a two-core
    machine than two, whose threads compete with the compiled vector environment's."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    if threads is not None:
        torch.set_num_threads(threads)

    cls = _algorithm(algo)
    if resume is not None:
        run = Path(resume)
        config = yaml.safe_load((run / "config.yaml").read_text())
        if config["algo"] != algo:
            raise ValueError(f"{run} was trained with {config['algo']}, not {algo}")
        params = dict(config["hyperparams"])
        params["policy_kwargs"] = _expression("policy_kwargs", params.get("policy_kwargs"))
        env_kwargs, seed = config["env_kwargs"], config["seed"]
        timesteps = int(timesteps or config["timesteps"])
    else:
        params = load_hyperparams(algo, hyperparams)
        params |= dict(overrides or {})
        timesteps = int(timesteps or params["n_timesteps"])
        env_kwargs = dict(env_kwargs or {})
        run = Path(out) / f"{algo}-seed{seed}"
        if (run / "config.yaml").exists():
            raise FileExistsError(f"{run} exists: resume it with --resume {run} or choose --out")
    n_envs = int(params.pop("n_envs", 16))
    params.pop("n_timesteps", None)
    policy = params.pop("policy", "MlpPolicy")
    normalize = _normalize_options(params.pop("normalize", None))
    noise = _action_noise(params)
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
        "versions": _versions(),
        "command": command,
    }
    run.mkdir(parents=True, exist_ok=True)
    stats = model_path = buffer = None
    if resume is not None:
        model_path, stats, buffer = _latest_checkpoint(run)
    train_env, eval_env = make_envs(n_envs, seed, env_kwargs, normalize, n_eval, stats)
    tensorboard = str(run / "tb") if _has_tensorboard() else None
    if model_path is not None:
        model = cls.load(model_path, env=train_env, tensorboard_log=tensorboard, device="cpu")
        if buffer is not None:
            model.load_replay_buffer(buffer)
        elif algo != "ppo":
            print(f"resuming {run} without a saved replay buffer: it starts empty", file=sys.stderr)
    else:
        if noise is not None:
            params["action_noise"] = noise
        model = cls(
            policy,
            train_env,
            seed=seed,
            verbose=0,
            tensorboard_log=tensorboard,
            device="cpu",
            **read_schedules(params),
        )
        (run / "config.yaml").write_text(yaml.safe_dump(saved, sort_keys=False))
    steps_per_call = train_env.num_envs  # callbacks count vector steps: n_envs cars each
    evaluation = _benchmark_eval_callback()(
        eval_env,
        n_eval_episodes=n_eval,
        eval_freq=max(1, eval_freq // steps_per_call),
        best_model_save_path=str(run),
        log_path=str(run),
        deterministic=True,
        verbose=0,
        csv_path=run / "evaluations.csv",
    )
    checkpoints = CheckpointCallback(
        max(1, checkpoint_freq // steps_per_call),
        str(run / "checkpoints"),
        save_vecnormalize=True,
        save_replay_buffer=save_replay_buffer,
    )
    remaining = timesteps - model.num_timesteps
    if remaining > 0:
        model.learn(
            remaining,
            callback=CallbackList([evaluation, checkpoints]),
            progress_bar=progress_bar and _has_progress_bar(),
            reset_num_timesteps=resume is None,
            tb_log_name=algo,
        )
    model.save(run / "model.zip")
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        normalizer.save(str(run / "vecnormalize.pkl"))
    learning_curve(run)
    train_env.close()
    eval_env.close()
    return run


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


def _versions() -> dict[str, str]:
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


def parse_env_kwargs(text: str) -> dict[str, Any]:
    """``--env-kwargs`` as JSON (``'{"damper": "lugre", "speed": 30}'``)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"--env-kwargs takes a JSON object; got {text!r} ({error})") from None
    if not isinstance(value, dict):
        raise ValueError(f"--env-kwargs takes a JSON object; got {text!r}")
    return value


__all__ = [
    "ALGOS",
    "ENV_ID",
    "VALIDATION_SEEDS_FROM",
    "learning_curve",
    "linear_schedule",
    "load_hyperparams",
    "make_envs",
    "parse_env_kwargs",
    "read_schedules",
    "train",
]
