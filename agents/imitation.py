"""A Stable-Baselines3 policy that learns from the nonlinear MPC by behaviour cloning
(``mr-suspension imitate``).

The recipe:

1. Demonstrations: the NMPC (:class:`~mr_suspension_env.controllers.NMPC`, its defaults: the
   Kalman estimate, the preview sensor's readings remembered) drives ``roads`` training roads
   (seeds from ``seed`` up, below the validation seeds) of ISO 8608 class C at 20 m/s for 20 s,
   all in one vector environment; every period's observation and the NMPC's action are kept.
   The observation is ``"kalman-wk"`` with the default preview sensor: the Kalman estimate, the
   measured accelerations and the coil current, the Wk weighting's states on the measured body
   acceleration (the comfort cost's memory, which the NMPC carries) and the 21 readings ahead.
2. Cloning: a PPO ``MlpPolicy`` (``net_arch``, tanh) is fitted to the demonstrations: its
   deterministic action (the Gaussian's mean) to the NMPC's action, mean squared error, Adam,
   minibatches of ``batch_size``, for ``epochs`` passes; the observations normalised by their
   mean and deviation over the demonstrations (a frozen ``VecNormalize``, as the agents of
   ``mr-suspension train`` carry).
3. The learning curve: after every ``eval_every`` epochs the policy drives the validation roads
   (seeds from 900,000, never trained on; the benchmark's from 1,000,000) and the run records
   the epochs, the demonstration steps, the wall time since the start and the episode figures
   (``evaluations.csv``, ``learning_curve.png``); the model of the last pass is kept.

The run folder has the layout of ``mr-suspension train``'s (``config.yaml`` with ``algo: ppo``,
``model.zip``, ``vecnormalize.pkl``), so ``compare --agent`` evaluates it. The ``imitation``
package would have been the
library for step 2, but its release pins Gymnasium 0.29 and Stable-Baselines3 2.2 (we run
Gymnasium 1.x and Stable-Baselines3 2.9): the cloning here is a plain regression loop.
"""

from __future__ import annotations

import csv
import pickle
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mr_suspension_env.agents.evaluation import VALIDATION_SEEDS_FROM
from mr_suspension_env.agents.train import _versions, check_training_seeds
from mr_suspension_env.benchmark.protocol import COMFORT, DEFLECTION, TYRE
from mr_suspension_env.controllers import NMPC
from mr_suspension_env.envs import VECTOR_ENVS
from mr_suspension_env.fingerprint import provenance

#: The environment the demonstrations and the agent run in (compare --preview's quarter car).
ENV_KWARGS: dict[str, Any] = {"observation": "kalman-wk", "preview": True}
#: The road of the demonstrations and the validation (the headline scenario).
ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0}
FIGURES = (COMFORT, DEFLECTION, TYRE)


def demonstrations(
    seeds: list[int], episode_length: float = 20.0
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """(observations (steps * roads, n), actions (steps * roads, 1), the NMPC's parameters)
    of the NMPC driving one car per road seed for one episode."""
    env = VECTOR_ENVS["quarter"](len(seeds), **ENV_KWARGS, **ROAD, episode_length=episode_length)
    expert = NMPC(env)
    obs, _ = env.reset(seed=seeds)
    observations, actions = [], []
    while True:
        action, _ = expert.predict(obs)
        observations.append(obs.copy())
        actions.append(action)
        obs, _, _, truncated, _ = env.step(action)
        if truncated.all():
            break
    env.close()
    return np.concatenate(observations), np.concatenate(actions), expert.parameters()


def _policy_mean(policy, obs):
    """The deterministic action (the Gaussian's mean) of an SB3 actor-critic policy."""
    features = policy.extract_features(obs, policy.pi_features_extractor)
    return policy.action_net(policy.mlp_extractor.forward_actor(features))


def validate(model, normalizer, seeds: list[int], episode_length: float = 20.0) -> dict[str, float]:
    """The mean episode figures and reward of the agent (and of 0 A) on ``seeds``."""
    from mr_suspension_env.agents.policy import AgentPredictor

    predictor = AgentPredictor(model, normalizer)
    env = VECTOR_ENVS["quarter"](
        2 * len(seeds), **ENV_KWARGS, **ROAD, episode_length=episode_length
    )
    obs, _ = env.reset(seed=seeds * 2)
    rewards = np.zeros(2 * len(seeds))
    n = len(seeds)
    while True:
        action = np.empty((2 * n, 1), dtype=np.float32)
        action[:n] = predictor.predict(obs[:n])[0]
        action[n:] = -1.0  # 0 A on the same roads
        obs, reward, _, truncated, info = env.step(action)
        rewards += reward
        if truncated.all():
            break
    env.close()
    metrics = info["episode_metrics"]
    out = {"mean_reward": float(np.mean(rewards[:n]))}
    for figure in FIGURES:
        values = np.asarray(metrics[figure], dtype=float)
        out[figure] = float(np.mean(values[:n]))
        out[f"{figure}_against_0A"] = float(np.mean(values[:n] / values[n:]))
    return out


def imitate(
    out: Path,
    roads: int = 64,
    seed: int = 0,
    epochs: int = 60,
    eval_every: int = 10,
    validation_roads: int = 8,
    net_arch: tuple[int, ...] = (64, 64),
    learning_rate: float = 1e-3,
    batch_size: int = 256,
    episode_length: float = 20.0,
    command: str = "",
) -> Path:
    """Run the recipe (see the module docstring) into ``out``; returns the run folder."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from mr_suspension_env.agents.vec_env import NativeVecEnv

    counts = {"roads": roads, "epochs": epochs, "eval_every": eval_every,
              "validation_roads": validation_roads, "batch_size": batch_size}  # fmt: skip
    for name, value in counts.items():
        if isinstance(value, bool) or not (isinstance(value, int) and value >= 1):
            raise ValueError(f"{name} must be a whole number >= 1; got {value!r}")
    if not (isinstance(learning_rate, float | int) and learning_rate > 0):
        raise ValueError(f"learning_rate must be > 0; got {learning_rate!r}")
    out = Path(out)
    check_training_seeds(seed, roads)
    torch.manual_seed(seed)
    started = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    obs, actions, expert = demonstrations(list(range(seed, seed + roads)), episode_length)
    collected = time.perf_counter() - started
    print(f"imitate: {len(obs)} demonstration steps of the NMPC in {collected:.0f} s", flush=True)

    venv = VecNormalize(
        NativeVecEnv(1, **ENV_KWARGS, **ROAD, episode_length=episode_length),
        norm_obs=True,
        norm_reward=False,
    )
    venv.obs_rms.mean, venv.obs_rms.var = obs.mean(axis=0), obs.var(axis=0)
    venv.training = False
    policy_kwargs = {"net_arch": list(net_arch), "log_std_init": -1.0}
    model = PPO("MlpPolicy", venv, policy_kwargs=policy_kwargs, seed=seed, device="cpu")
    policy = model.policy
    x = torch.as_tensor(venv.normalize_obs(obs.astype(np.float32)), dtype=torch.float32)
    y = torch.as_tensor(actions, dtype=torch.float32)
    optimiser = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    validation = list(range(VALIDATION_SEEDS_FROM, VALIDATION_SEEDS_FROM + validation_roads))
    rows = []
    for epoch in range(1, epochs + 1):
        order = torch.randperm(len(x))
        for first in range(0, len(x), batch_size):
            batch = order[first : first + batch_size]
            loss = torch.mean((_policy_mean(policy, x[batch]) - y[batch]) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
        if epoch % eval_every == 0 or epoch == epochs:
            with torch.no_grad():
                fit = float(torch.mean((_policy_mean(policy, x) - y) ** 2))
            row = {
                "epochs": epoch,
                "timesteps": len(obs),
                "seconds": round(time.perf_counter() - started, 1),
                "loss": fit,
                **validate(model, venv, validation, episode_length),
            }
            rows.append(row)
            print(
                f"imitate: epoch {epoch}, loss {fit:.4f}, validation a_w "
                f"{100 * row['weighted_rms_against_0A']:.1f} % of 0 A's, {row['seconds']:.0f} s",
                flush=True,
            )
    model.save(out / "model.zip")
    with (out / "vecnormalize.pkl").open("wb") as handle:
        venv.venv = None  # the statistics alone, as train's saved VecNormalize
        pickle.dump(venv, handle)
    with (out / "evaluations.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    _learning_curve(out, rows)
    config = {
        "algo": "ppo",
        "timesteps": 0,  # no reinforcement learning: behaviour cloning of the NMPC
        "seed": seed,
        "env_kwargs": dict(ENV_KWARGS),
        "episode_length": episode_length,
        "hyperparams": {
            "policy": "MlpPolicy",
            "policy_kwargs": repr(policy_kwargs),
            "normalize": {"norm_obs": True, "norm_reward": False},
        },
        "imitation": {
            "expert": {"NMPC": expert},
            "roads": roads,
            "demonstration_steps": len(obs),
            "epochs": epochs,
            "learning_rate": learning_rate,
            "batch_size": batch_size,
            "seconds": rows[-1]["seconds"],
        },
        "training_seeds": [seed, seed + roads - 1],
        "validation_seeds": [validation[0], validation[-1]],
        "versions": _versions(),
        **provenance("quarter"),
        "command": command or "mr-suspension " + " ".join(sys.argv[1:]),
    }
    (out / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    return out


def _learning_curve(run: Path, rows: list[dict[str, Any]]) -> None:
    """a_w against 0 A on the validation roads against epochs and wall time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    aw = [r["weighted_rms_against_0A"] for r in rows]
    left.plot([r["epochs"] for r in rows], aw, marker=".")
    left.set_xlabel(f"epochs over {rows[0]['timesteps']} demonstration steps")
    right.plot([r["seconds"] for r in rows], aw, marker=".", color="C1")
    right.set_xlabel("wall time [s] (demonstrations included)")
    left.set_ylabel("a_w / a_w at 0 A\n(validation roads)")
    for ax in (left, right):
        ax.grid(alpha=0.3)
    fig.suptitle(f"{run.name}: behaviour cloning of the NMPC")
    fig.tight_layout()
    fig.savefig(run / "learning_curve.png", dpi=120)
    plt.close(fig)
