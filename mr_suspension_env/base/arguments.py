"""argparse types shared by the command-line tools: each refuses a bad value with a message
that names the option and what it takes."""

from __future__ import annotations

import argparse


def names(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def count(name: str, low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f"{name} takes an integer >= {low}; got {text!r}")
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
