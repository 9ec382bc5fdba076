"""argparse types shared by the command-line tools: each refuses a bad value with a message
that names the option and what it takes."""

from __future__ import annotations

import argparse
import inspect
from pathlib import Path


def names(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def count(name: str, low: int, high: int | None = None):
    """An integer of at least ``low`` (and at most ``high``)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low or (high is not None and value > high):
            within = f">= {low}" if high is None else f"from {low} to {high}"
            raise argparse.ArgumentTypeError(f"{name} takes an integer {within}; got {text!r}")
        return value

    return parse


def positive(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        if not value > 0:
            raise argparse.ArgumentTypeError(f"{name} takes a number > 0; got {text!r}")
        return value

    return parse


def output_folder(text: str, option: str = "--out") -> Path:
    """The folder ``option`` names, created and written to once as a probe, so that a folder
    the results cannot be written to fails before the work starts."""
    if not text.strip():
        raise ValueError(f"{option} needs a folder name; got an empty one")
    folder = Path(text)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{option} {text}: a file of that name exists; name a folder")
    probe = folder / ".mr-suspension-probe"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise ValueError(f"{option} {text}: cannot be written there ({error})") from None
    return folder


def check_keywords(function, kwargs, what: str) -> None:
    """A TypeError naming ``what`` (the environment a user asked for) and the options it
    takes if ``kwargs`` holds one ``function`` does not take: Python's own message names the
    function, which the user never called."""
    parameters = inspect.signature(function).parameters
    empty = inspect.Parameter.empty  # a parameter without a default is the function's own
    unknown = [n for n in kwargs if n not in parameters or parameters[n].default is empty]
    if unknown:
        options = [n for n, p in parameters.items() if p.default is not empty]
        raise TypeError(f"{what} takes no argument {', '.join(map(repr, unknown))}; its "
                        f"arguments are {', '.join(options)}")  # fmt: skip
