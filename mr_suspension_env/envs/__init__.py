"""Gymnasium environments: the quarter car (single and native vector) and the half and full
car (:mod:`~mr_suspension_env.envs.body_car`)."""

from typing import Any

from mr_suspension_env.envs.body_car import (
    MRFullCarEnv,
    MRFullCarVectorEnv,
    MRHalfCarEnv,
    MRHalfCarVectorEnv,
)
from mr_suspension_env.envs.body_spec import body_config_of
from mr_suspension_env.envs.quarter_car import MRQuarterCarEnv
from mr_suspension_env.envs.spec import config_of
from mr_suspension_env.envs.vector import MRQuarterCarVectorEnv

#: The native vector environment of each vehicle: the ``car`` of a scenario or a training run
#: ("quarter", "half", "full").
VECTOR_ENVS = {"quarter": MRQuarterCarVectorEnv, "half": MRHalfCarVectorEnv,
               "full": MRFullCarVectorEnv}  # fmt: skip


def check_env_kwargs(env_kwargs: dict[str, Any]) -> None:
    """Resolve the keyword arguments of a vehicle's environment (``car`` among them names the
    vehicle, default "quarter"): their errors now, before any work starts."""
    kwargs = dict(env_kwargs)
    car = kwargs.pop("car", "quarter")
    if car not in VECTOR_ENVS:
        raise ValueError(f"unknown car {car!r}; choose one of {list(VECTOR_ENVS)}")
    if car == "quarter":
        config_of(kwargs)
    else:
        body_config_of(car, kwargs)


__all__ = [
    "VECTOR_ENVS",
    "MRFullCarEnv",
    "MRFullCarVectorEnv",
    "MRHalfCarEnv",
    "MRHalfCarVectorEnv",
    "MRQuarterCarEnv",
    "MRQuarterCarVectorEnv",
    "check_env_kwargs",
]
