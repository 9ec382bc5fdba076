"""The benchmark's reports: the terminal summary, results.md, results.csv, results.json and the
figures."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import math
import os
import tempfile
import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

import numpy as np

from mr_suspension_env.benchmark.figures import draw_all
from mr_suspension_env.benchmark.protocol import (
    BODY_METRICS,
    BUMP_METRICS,
    COMFORT,
    DEFLECTION,
    METRICS,
    TYRE,
)
from mr_suspension_env.benchmark.results import Result
from mr_suspension_env.controllers.evaluate import Policy
from mr_suspension_env.envs.body_spec import make_body_config
from mr_suspension_env.envs.spec import make_config


def _cell(row: dict[str, Any], factor: float, reference: bool) -> str:
    """``mean ± half`` and, for a policy other than the reference, ``(change % ± half %)``."""
    mean, half = row["mean"] * factor, row["ci95"] * factor
    text = f"{mean:.3g}" if math.isnan(half) else f"{mean:.3g} ± {half:.2g}"
    ref = row["mean"] - row.get("change", math.nan)
    if not reference and np.isfinite(row.get("change_pct", math.nan)) and ref:
        text += f" ({row['change_pct']:+.1f} ± {100 * row['change_ci95'] / ref:.1f} %)"
    return text


def tables(
    result: Result, metrics: Sequence[str] | None = None
) -> list[tuple[str, list[list[str]]]]:
    """(title, rows) per scenario and for the frontier gains; the first row is the header.
    ``metrics`` selects the metric columns (default: all of the scenario's)."""
    units = {**METRICS, **BUMP_METRICS, **BODY_METRICS}
    rows = {(r["scenario"], r["policy"], r["metric"]): r for r in result.rows()}
    out = []
    for scenario in result.scenarios:
        names = [m for m in result.metric_names(scenario) if metrics is None or m in metrics]
        shares = [f"{units[m][0]}: share of bound" for m in result.bounds]
        body = [["policy", *(f"{units[m][0]} [{units[m][1]}]" for m in names), *shares]]
        for policy in result.policies:
            share = result.share(scenario.name, policy.name)
            body.append(
                [
                    policy.name,
                    *(
                        _cell(
                            rows[(scenario.name, policy.name, m)],
                            units[m][2],
                            policy.name == result.reference,
                        )
                        for m in names
                    ),
                    *(f"{round(100 * s)} %" if np.isfinite(s) else "-" for s in share.values()),
                ]
            )
        out.append((f"{scenario.label} ({scenario.name}, {scenario.episode_length:g} s)", body))
    gains = result.frontier()
    if gains:
        body = [
            [
                "policy",
                "deflection at same comfort",
                "tyre load at same comfort",
                "comfort at same deflection",
                "better than 0 A on",
                "note",
            ]
        ]
        for policy in result.policies:
            g = gains[policy.name]
            note = f"beyond the frontier's {', '.join(g['outside'])} range" if g["outside"] else ""
            body.append(
                [
                    policy.name,
                    f"{100 * g['deflection_gain']:+.1f} %",
                    f"{100 * g['tyre_load_gain']:+.1f} %",
                    f"{100 * g['comfort_gain']:+.1f} %",
                    ", ".join(_beats_reference(result, policy.name)) or "nothing",
                    note,
                ]
            )
        out.append((f"Beyond passive: frontier gains on {result.headline.label}", body))
    return out


PREAMBLE = (
    "mean ± 95 % interval over the seeds; in brackets the paired change against 0 A on the "
    "same roads, in % of 0 A (± its 95 % interval).{bound} Frontier gains: positive is better "
    "than the passive frontier (the constant currents) at the same comfort or deflection."
)
#: The preamble's sentence on the bound, in a run that has one.
BOUND_NOTE = (
    " Share of bound: the mean change against 0 A as a share of the clairvoyant bound's (the "
    "commands that minimise a_w, or the deflection, knowing the road, with the other figures "
    "no worse than 0 A's)."
)


def _preamble(result: Result) -> str:
    return PREAMBLE.format(bound=BOUND_NOTE if result.bounds else "")


def markdown(result: Result) -> str:
    """Every table as Markdown."""
    lines = [
        f"Seeds {result.seeds[0]}-{result.seeds[-1]} ({len(result.seeds)} roads per "
        f"scenario); {_preamble(result)}",
        "",
    ]
    for title, body in tables(result):
        lines += [f"### {title}", "", _markdown_row(body[0]), "|---" * len(body[0]) + "|"]
        lines += [_markdown_row(row) for row in body[1:]]
        lines.append("")
    return "\n".join(lines)


def _markdown_row(cells: list[str]) -> str:
    """A Markdown table row; a '|' inside a cell (the label "peak |a_s|") is escaped."""
    return "| " + " | ".join(cell.replace("|", r"\|") for cell in cells) + " |"


#: The terminal's width the summary keeps to.
COLUMNS = 100
#: The headline figures of the terminal summary: (metric, column title, unit, factor).
HEADLINE = ((COMFORT, "a_w", "m/s²", 1.0), (DEFLECTION, "deflection", "mm", 1e3),
            (TYRE, "tyre load", "% static", 100.0))  # fmt: skip
#: The share-of-bound columns' titles.
SHARES = {COMFORT: "share a_w", DEFLECTION: "share defl."}


def text(result: Result) -> str:
    """The summary for a terminal, at most :data:`COLUMNS` wide: per scenario the paired
    change of the headline figures against 0 A (0 A's own means in its row) and the share of
    the bound, then the frontier gains; every table in full is in results.md."""
    lines = textwrap.wrap(
        f"{len(result.seeds)} road seeds from {result.seeds[0]}. Per scenario: the paired change "
        "against 0 A on the same roads, % of 0 A's mean ± its 95 % interval (0 A's row: its "
        "means); share of bound: the change as a share of the clairvoyant bound's. The full "
        "tables, intervals of every figure and the metrics beside these are in results.md.",
        COLUMNS,
    )
    for scenario in result.scenarios:
        figures = [h for h in HEADLINE if h[0] in result.metric_names(scenario)]
        body = [["policy", *(f"{label} %" for _, label, _, _ in figures),
                 *(SHARES[figure] for figure in result.bounds)]]  # fmt: skip
        for policy in result.policies:
            row = [policy.name]
            for metric, _, unit, factor in figures:
                change, half, base = result.change(scenario.name, policy.name, metric)
                if policy.name == result.reference:
                    row.append(f"{factor * base:.3g} {unit}")
                else:
                    row.append(f"{100 * change / base:+.1f} ± {100 * half / base:.1f}")
            shares = result.share(scenario.name, policy.name).values()
            row += [f"{round(100 * s)} %" if np.isfinite(s) else "-" for s in shares]
            body.append(row)
        lines += ["", f"{scenario.label} ({scenario.name}, {scenario.episode_length:g} s)"]
        lines += _aligned(body)
    gains = result.frontier()
    if gains:
        lines += ["", f"Beyond passive on {result.headline.label}: frontier gains, % (deflection "
                  "and tyre load at the same a_w, a_w at the same deflection; * outside the "
                  "frontier's range, see results.md)"]  # fmt: skip
        body = [["policy", "deflection", "tyre load", "a_w", "better than 0 A on"]]
        for policy in result.policies:
            g = gains[policy.name]
            mark = "*" if g["outside"] else ""
            keys = ("deflection_gain", "tyre_load_gain", "comfort_gain")
            better = ", ".join(_beats_reference(result, policy.name)) or "nothing"
            body.append([policy.name + mark, *(f"{100 * g[k]:+.1f}" for k in keys), better])
        lines += _aligned(body)
    return "\n".join(textwrap.fill(line, COLUMNS) if len(line) > COLUMNS else line
                     for line in lines)  # fmt: skip


def _aligned(body: list[list[str]]) -> list[str]:
    """The rows in columns two spaces apart: the names and the last column (words) to the
    left, the numbers between to the right."""
    widths = [max(len(row[k]) for row in body) for k in range(len(body[0]))]
    last = len(widths) - 1
    words = {0} | ({last} if body[1][last][:1] not in "+-0123456789" else set())
    return ["  ".join(cell.ljust(w) if k in words else cell.rjust(w)
                      for k, (cell, w) in enumerate(zip(row, widths, strict=True))).rstrip()
            for row in body]  # fmt: skip


def _beats_reference(result: Result, name: str) -> list[str]:
    """The headline metrics (comfort, deflection, tyre load) on which ``name`` is better than
    0 A with 95 % confidence (the paired interval lies below zero)."""
    if name == result.reference:
        return []
    out = []
    for metric, label in ((COMFORT, "comfort"), (DEFLECTION, "deflection"), (TYRE, "tyre load")):
        change, half, _ = result.change(result.headline.name, name, metric)
        if change + half < 0:
            out.append(label)
    return out


def _parameters(policy: Policy, settings: dict[str, Any]) -> dict[str, Any]:
    """A policy's parameters as run: a controller's own (its tuned gains), built once for the
    configuration of the run."""
    if settings.get("car", "quarter") != "quarter":
        config = make_body_config(settings["car"], damper=settings.get("damper", "anfis"),
                                  observation=policy.observation or "sensors",
                                  preview=settings.get("preview", False))  # fmt: skip
    else:
        env = {key: settings[key] for key in ("damper", "vehicle", "preview") if key in settings}
        config = make_config(observation=policy.observation, **(env | policy.env_kwargs))
    built = policy.make(config)
    own = built.parameters() if hasattr(built, "parameters") else {}
    return {**policy.parameters, **own}


def _plain(env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """A policy's own environment arguments as JSON values (a sensor's spec as its fields)."""
    return {k: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v
            for k, v in env_kwargs.items()}  # fmt: skip


#: The files every run writes; a run replaces these and the optional ones, so a folder holds
#: one run's files.
RESULT_FILES = (
    "results.csv",
    "results.md",
    "results.json",
    *(
        f"{figure}.{kind}"
        for figure in ("bars", "frontier", "transmissibility", "bump")
        for kind in ("png", "pdf")
    ),
)
#: The files of some runs only: --robustness, --agents-from.
OPTIONAL_FILES = ("robustness.md", "aggregate.md", "aggregate.json", "aggregate_profiles.png")


def write(
    result: Result, folder: str | Path, extra: dict[str, str] | None = None
) -> dict[str, Path]:
    """Write results.csv, results.md, results.json, the figures and the ``extra`` files (name:
    text) into ``folder`` and return the paths by name. The files are written into a staging
    folder beside it first, then, holding a lock on ``folder``, the previous run's files are
    removed and the new ones moved in: two runs into one folder leave the files of one of
    them, not a mix (other files in the folder are left alone)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".staging-", dir=folder) as staging:
        written = _write_files(result, Path(staging))
        for name, text in (extra or {}).items():  # more files of the run (robustness.md)
            written[name] = Path(staging) / name
            written[name].write_text(text)
        with _locked(folder):
            for name in (*RESULT_FILES, *OPTIONAL_FILES):
                (folder / name).unlink(missing_ok=True)
            for path in written.values():
                os.replace(path, folder / path.name)
    return {key: folder / path.name for key, path in written.items()}


@contextlib.contextmanager
def _locked(folder: Path):
    """An exclusive lock on the folder itself, waiting for another holder (POSIX; where there
    is no ``fcntl`` the files are still staged, without the lock)."""
    if fcntl is None:  # pragma: no cover - not POSIX
        yield
        return
    handle = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        os.close(handle)  # releases the lock


def _write_files(result: Result, folder: Path) -> dict[str, Path]:
    """Every result file of ``result`` into ``folder``, by name."""
    paths = {
        "csv": folder / "results.csv",
        "markdown": folder / "results.md",
        "json": folder / "results.json",
    }
    rows = result.rows()
    with paths["csv"].open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    paths["markdown"].write_text(markdown(result))
    document = {
        "settings": result.settings,
        "seeds": result.seeds,
        "scenarios": [
            {"name": s.name, "label": s.label, "episode_length": s.episode_length}
            for s in result.scenarios
        ],
        "policies": [
            {
                "name": p.name,
                "kind": p.kind,
                "observation": p.observation,
                **({"environment": _plain(p.env_kwargs)} if p.env_kwargs else {}),
                "parameters": _parameters(p, result.settings),
            }
            for p in result.policies
        ],
        "rows": rows,
        "per_seed": {
            s: {p: {m: v.tolist() for m, v in table.items()} for p, table in by.items()}
            for s, by in result.metrics.items()
        },
        "frontier_gains": result.frontier(),
        "frequencies": result.frequencies,
        "transmissibility": {k: v.tolist() for k, v in result.transmissibility.items()},
    }
    paths["json"].write_text(json.dumps(document, indent=1, allow_nan=True))

    paths |= draw_all(result, folder)
    return paths
