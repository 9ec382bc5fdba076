"""A training run's configuration: rl-zoo3's hyper-parameter files, their schedules and
expressions, and the environment arguments of the command line."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

#: The environment id that the hyper-parameter files are keyed on.
ENV_ID = "MRQuarterCar-v0"
HYPERPARAMS = Path(__file__).with_name("hyperparams")


def read_expression(name: str, text: Any) -> Any:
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
            params[key] = read_expression(key, params[key])
    return params


def normalize_options(value: Any) -> dict[str, Any] | None:
    if value in (None, False):
        return None
    if value is True:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    raise ValueError(f"normalize must be true, false or a dict; got {value!r}")


def action_noise(params: dict[str, Any]):
    from stable_baselines3.common.noise import NormalActionNoise

    kind, std = params.pop("noise_type", None), params.pop("noise_std", None)
    if kind is None:
        return None
    if kind != "normal":
        raise ValueError(f"noise_type {kind!r} is not supported here; use 'normal'")
    return NormalActionNoise(np.zeros(1), np.full(1, float(std)))


def parse_env_kwargs(text: str) -> dict[str, Any]:
    """``--env-kwargs`` as JSON (``'{"damper": "lugre", "speed": 30}'``)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"--env-kwargs takes a JSON object; got {text!r} ({error})") from None
    if not isinstance(value, dict):
        raise ValueError(f"--env-kwargs takes a JSON object; got {text!r}")
    return value
