"""Stable-Baselines3 training and evaluation for the MR suspension environment (the ``rl``
extra). Importing this package imports neither Stable-Baselines3 nor torch."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

#: The algorithms ``mr-suspension train`` runs.
ALGOS = ("ppo", "sac", "td3")

#: Trained agents that ship with the package, one run folder each.
SHIPPED = Path(__file__).with_name("shipped")


def shipped_agents() -> list[Path]:
    """The shipped agents' run folders, if Stable-Baselines3 is installed to run them."""
    if importlib.util.find_spec("stable_baselines3") is None:
        print("note: the shipped agents need Stable-Baselines3 (the rl extra)", file=sys.stderr)
        return []
    return sorted(model.parent for model in SHIPPED.glob("*/model.zip"))


__all__ = ["ALGOS", "SHIPPED", "shipped_agents"]
