"""A training run's saved models: the checkpoints and the final model, found by their step
counts, loaded, and a checkpoint saved on demand (an interruption)."""

from __future__ import annotations

import json
import re
import zipfile
from pathlib import Path

#: What Stable-Baselines3 raises loading a damaged model file, or one of another algorithm.
LOAD_ERRORS = (OSError, ValueError, KeyError, EOFError, RuntimeError, AttributeError,
               zipfile.BadZipFile)  # fmt: skip


def load_model(cls, path: Path, what: str = "", hint: str = "", **kwargs):
    """``cls.load(path, **kwargs)`` (a Stable-Baselines3 algorithm's class), or a ValueError:
    "``path`` cannot be loaded ``what`` (the error) ``hint``"."""
    try:
        return cls.load(path, **kwargs)
    except LOAD_ERRORS as error:
        raise ValueError(
            f"{path} cannot be loaded{what} ({type(error).__name__}: {error}){hint}"
        ) from None


def saved_steps(model: Path) -> int:
    """The environment steps a saved Stable-Baselines3 model had trained (its ``data``)."""
    try:
        with zipfile.ZipFile(model) as archive:
            return int(json.loads(archive.read("data"))["num_timesteps"])
    except (OSError, KeyError, ValueError, TypeError, zipfile.BadZipFile) as error:
        raise ValueError(
            f"{model} is not a Stable-Baselines3 model that can be read ({error}); "
            "it is damaged: delete it to resume from an earlier checkpoint"
        ) from None


def latest_checkpoint(run: Path) -> tuple[Path, Path | None, Path | None]:
    """The newest model of a run by its step count, the checkpoints' and the final model
    alike (a resumed run's final model is newer than its last checkpoint), with its
    normalisation statistics and replay buffer where they were saved."""
    found = []
    for model in (run / "checkpoints").glob("rl_model_*_steps.zip"):
        steps = re.findall(r"_(\d+)_steps", model.name)[0]
        stats = run / "checkpoints" / f"rl_model_vecnormalize_{steps}_steps.pkl"
        buffer = run / "checkpoints" / f"rl_model_replay_buffer_{steps}_steps.pkl"
        found.append((int(steps), 0, model, stats, buffer))
    final = run / "model.zip"
    if final.exists():  # preferred at equal steps: it is what the run ended with
        found.append((saved_steps(final), 1, final, run / "vecnormalize.pkl", None))
    if not found:
        raise FileNotFoundError(f"{run} holds no checkpoint and no model.zip to resume from")
    _, _, model, stats, buffer = max(found, key=lambda entry: entry[:2])
    return model, stats if stats.exists() else None, buffer if buffer and buffer.exists() else None


def has_model(run: Path) -> bool:
    """Whether the run folder holds a model to resume from (a checkpoint or the final one)."""
    return (run / "model.zip").exists() or any((run / "checkpoints").glob("rl_model_*_steps.zip"))


def save_checkpoint(model, run: Path) -> Path:
    """A checkpoint of the model and its normalisation statistics at its step count, named as
    the checkpoints of training are (so that resume takes it)."""
    steps = model.num_timesteps
    folder = run / "checkpoints"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"rl_model_{steps}_steps.zip"
    model.save(path)
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        normalizer.save(str(folder / f"rl_model_vecnormalize_{steps}_steps.pkl"))
    return path
