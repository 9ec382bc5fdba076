"""The package's version, from one source: its installed metadata (pyproject.toml)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version


def package_version() -> str:
    """The installed version of mr-suspension-env ("unknown" for sources never installed)."""
    try:
        return version("mr-suspension-env")
    except PackageNotFoundError:
        return "unknown"
