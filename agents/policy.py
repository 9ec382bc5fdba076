"""A trained agent as a benchmark policy (``mr-suspension compare --agent PATH``).

PATH is a run folder of ``mr-suspension train`` (its ``model.zip``, ``vecnormalize.pkl`` and
``config.yaml``) or a model file inside one. The agent observes what it was trained on (the
observation mode in its config), with the observation normalisation of its training frozen,
and acts deterministically.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mr_suspension_env.agents import SHIPPED
from mr_suspension_env.agents.checkpoints import load_model
from mr_suspension_env.controllers.evaluate import Policy


class AgentPredictor:
    """``predict`` on a batch of raw observations: normalised as in training, then the SB3
    model's deterministic action.

    Each prediction runs on one torch thread (torch's own count is restored after it), as
    ``mr-suspension train`` trains: the policies are small networks evaluated for a few cars
    at a time, which a second thread does not speed up, and on a machine with other work on
    it torch's threads wait for a core at every layer (a 64x64 network took 0.5-8 ms a call
    with two threads there, 15 us with one).
    """

    def __init__(self, model: Any, normalizer: Any | None) -> None:
        self.model, self.normalizer = model, normalizer

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        import torch

        obs = np.asarray(observation, dtype=np.float32)
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            return self.model.predict(obs, state, episode_start, deterministic)
        finally:
            torch.set_num_threads(threads)


def run_folder(path: Path) -> tuple[Path, Path]:
    """(run folder, model file) of a run folder or of its model file."""
    if path.is_dir():
        return path, path / "model.zip"
    return path.parent, path


def load(path: str | Path) -> tuple[AgentPredictor, dict[str, Any]]:
    """The predictor of a trained agent and its run's configuration."""
    from mr_suspension_env.agents.train import algorithm_class

    run, model_file = run_folder(Path(path))
    config_file = run / "config.yaml"
    lacking = [f.name for f in (model_file, config_file) if not f.exists()]
    if lacking:
        raise FileNotFoundError(
            f"{path} is not a run of mr-suspension train: it lacks {' and '.join(lacking)}"
        )
    try:
        config = yaml.safe_load(config_file.read_text())
        algo = config["algo"]
    except (yaml.YAMLError, TypeError, KeyError) as error:
        raise ValueError(
            f"{config_file} is not a run configuration with an algo ({error})"
        ) from None
    # a model of another algorithm than config.yaml names fails here too
    named = f" as the {algo} model {config_file.name} names"
    model = load_model(algorithm_class(algo), model_file, what=named, device="cpu")
    normalizer = None
    stats = run / "vecnormalize.pkl"
    if (config.get("hyperparams") or {}).get("normalize") is not None and not stats.exists():
        raise FileNotFoundError(
            f"{run} was trained with normalised observations but holds no vecnormalize.pkl: "
            "without its statistics the agent would see observations it was not trained on"
        )
    if stats.exists():
        try:
            with stats.open("rb") as handle:
                normalizer = pickle.load(handle)  # a VecNormalize without its venv: statistics
        except (pickle.UnpicklingError, EOFError, AttributeError, ValueError) as error:
            raise ValueError(
                f"{stats} is not readable normalisation statistics ({error})"
            ) from None
        normalizer.training = False
    return AgentPredictor(model, normalizer), config


def shown_path(run: Path) -> str:
    """A run folder as a results file records it: a shipped agent by its folder in the
    package (the same on every machine), another relative to the working folder where it lies
    below it, else absolute."""
    run = run.resolve()
    if run.parent == SHIPPED.resolve():
        return f"mr_suspension_env/agents/shipped/{run.name}"
    try:
        return str(run.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(run)


def agent_policy(path: str | Path, name: str | None = None) -> Policy:
    """The benchmark policy of a trained agent, named ``agent:<run folder>`` by default."""
    predictor, config = load(path)
    run, _ = run_folder(Path(path))
    observation = config.get("env_kwargs", {}).get("observation", "sensors")
    return Policy(
        name or f"agent:{run.name}",
        lambda env: predictor,
        observation=observation,
        kind="agent",
        parameters={
            "algo": config["algo"],
            "run": shown_path(run),
            "timesteps": config["timesteps"],
            "env_kwargs": config.get("env_kwargs", {}),
            "fingerprint": config.get("fingerprint"),
        },
    )
