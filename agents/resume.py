"""What ``mr-suspension train --resume`` checks before it continues a run: the run's
configuration, readable and complete, and nothing asked of the resume that it cannot change
(another seed, environment, hyper-parameter file or engine)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from mr_suspension_env.fingerprint import car_fingerprint


def resumed_config(run: Path, algo: str) -> dict[str, Any]:
    """The configuration of the run to resume, checked."""
    if not (run / "config.yaml").is_file():
        raise FileNotFoundError(f"--resume {run}: not a run folder of mr-suspension train")
    try:
        config = yaml.safe_load((run / "config.yaml").read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"{run}/config.yaml cannot be read ({error})") from None
    lacking = [key for key in ("algo", "timesteps", "seed", "env_kwargs", "hyperparams")
               if not isinstance(config, dict) or key not in config]  # fmt: skip
    if lacking:
        raise ValueError(f"{run}/config.yaml is not a run's configuration: it lacks {lacking}")
    if config["algo"] != algo:
        raise ValueError(f"{run} was trained with {config['algo']}, not {algo}")
    return config


def check_unchanged(run: Path, config: dict, seed, env_kwargs, hyperparams) -> None:
    """Refuse what a resume cannot change: a seed or environment other than the run's, and
    another hyper-parameter file."""
    changed = []
    if seed is not None and seed != config["seed"]:
        changed.append(f"--seed {seed} (the run's: {config['seed']})")
    if env_kwargs is not None and dict(env_kwargs) != dict(config["env_kwargs"]):
        changed.append(f"--env-kwargs {dict(env_kwargs)} (the run's: {config['env_kwargs']})")
    if hyperparams is not None:
        changed.append(f"--hyperparams {hyperparams} (the run keeps its own)")
    engine, today = (
        config.get("fingerprint"),
        car_fingerprint(config["env_kwargs"].get("car", "quarter")),
    )
    if engine is not None and engine != today:
        raise ValueError(f"{run} was trained on the engine of fingerprint {engine}, not on this "
                         f"one's ({today}): start a new run (--out)")  # fmt: skip
    if changed:
        raise ValueError(f"--resume {run} continues the run as it began; leave out "
                         f"{', '.join(changed)}, or start a new run with --out")  # fmt: skip
