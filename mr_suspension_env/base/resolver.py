"""Resolve components passed by short name or as instances."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any


def resolve(
    kind: str, name: Any, registry: Mapping[str, Callable[..., Any]], base: type, **params: Any
) -> Any:
    """An instance of ``base`` passes through; a name is looked up in ``registry`` and built.

    The one resolver behind :func:`~mr_suspension_env.dampers.make_damper` and
    :func:`~mr_suspension_env.roads.make_road`; unknown names list the allowed ones.
    """
    if isinstance(name, base):
        if params:
            raise TypeError(f"cannot apply parameters {sorted(params)} to a {kind} instance")
        return name
    try:
        factory = registry[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown {kind} {name!r}; choose one of {sorted(registry)} or pass a {base.__name__}"
        ) from None
    return factory(**params)
