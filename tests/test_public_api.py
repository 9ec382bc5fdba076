"""The public API is what each package's ``__all__`` names (docs/api.md): every package has
one, every name in it exists, and the registered environments are the fingerprinted ones."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import pytest
from gymnasium.envs.registration import registry

import mr_suspension_env
from mr_suspension_env import fingerprint

# the three kept at the repository's top level are installed as subpackages too
INSIDE = [f"mr_suspension_env.{m.name}"
          for m in pkgutil.iter_modules(mr_suspension_env.__path__) if m.ispkg]  # fmt: skip
PACKAGES = sorted({"mr_suspension_env", "mr_suspension_env.controllers",
                   "mr_suspension_env.benchmark", "mr_suspension_env.agents", *INSIDE})  # fmt: skip


@pytest.mark.parametrize("name", PACKAGES)
def test_each_package_names_its_public_api(name):
    package = importlib.import_module(name)
    assert hasattr(package, "__all__"), f"{name} has no __all__"
    missing = [entry for entry in package.__all__ if not hasattr(package, entry)]
    assert not missing, f"{name}.__all__ names {missing}, which it lacks"


@pytest.mark.parametrize("name", [*PACKAGES, "mr_suspension_env.fingerprint"])
def test_the_docs_list_every_public_name(name):
    table = (Path(__file__).parents[1] / "docs" / "api.md").read_text()
    row = next((line for line in table.splitlines() if line.startswith(f"| `{name}` |")), "")
    names = importlib.import_module(name).__all__
    assert all(f"`{entry}`" in row for entry in names) or (not names and not row), name


def test_every_registered_environment_has_a_golden_ride():
    ours = sorted(env_id for env_id in registry if env_id.startswith("MR"))
    assert ours == sorted(fingerprint.IDS)


def test_the_version_is_the_package_metadata():
    from importlib.metadata import version

    assert mr_suspension_env.__version__ == version("mr-suspension-env")


def test_the_command_line_says_its_version(capsys):
    from mr_suspension_env.cli import main

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"mr-suspension-env {mr_suspension_env.__version__}"


def test_every_option_of_every_command_has_help():
    import argparse

    from mr_suspension_env.cli import build_parser

    commands = next(a for a in build_parser()._actions
                    if isinstance(a, argparse._SubParsersAction))  # fmt: skip
    lacking = [f"{name} {' '.join(action.option_strings) or action.dest}"
               for name, sub in commands.choices.items() for action in sub._actions
               if not action.help]  # fmt: skip
    assert not lacking
