"""Rewrite the results tables of README.md and docs/*.md from the results files.

    python docs/tables.py           # rewrite every generated block
    python docs/tables.py --check   # exit 1, naming the files, if any block differs

A generated block is everything between a line ``<!-- generated: SPEC -->`` and the next line
``<!-- /generated -->``. SPEC names what goes there:

* ``headline [RESULTS.json]``: the headline scenario of ``experiments/results/compare/
  results.json`` (or of RESULTS.json; the first scenario of the run): a_w, RMS deflection and
  RMS tyre load (and on the half and full car the vibration total value a_v) of the 0 A
  reference, the middle and the highest constant current and every other policy, with the
  paired change against 0 A;
* ``against [RESULTS.json] REFERENCE POLICY ...``: each policy's paired change against
  REFERENCE on the same roads, per random-road scenario of results.json (default: the
  recorded compare run's; what ``experiments/against.py`` prints);
* ``copy PATH`` or ``copy PATH#HEADING``: a Markdown results file verbatim, without its
  ``# `` title line, or the part of it under the heading HEADING (up to the next heading of
  the same or a higher level);
* ``evaluations PATH``: the last evaluation of a training run's ``evaluations.csv``;
* ``collection``: ``speed/results/collection.json``;
* ``anfis-speed``: ``speed/results/anfis.json``;
* ``speed``: the floors of ``speed/results/run.json`` (``python -m speed.run --record``);
* ``sweep-speed``: ``speed/results/sweep.json`` (``python -m speed.sweep --record``);
* ``body-speed``: ``speed/results/body.json`` (``python -m speed.body --record``).

The script reads files of the repository only (JSON, CSV, Markdown); of the package it uses
the benchmark's scenario names, bound names and paired statistics.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mr_suspension_env.benchmark.bounds import bound_name
from mr_suspension_env.benchmark.protocol import parse_scenario
from mr_suspension_env.benchmark.stats import paired_change

ROOT = Path(__file__).resolve().parents[1]
#: The files whose generated blocks are kept up to date.
TARGETS = ("README.md", "docs/*.md")
COMPARE = ROOT / "experiments/results/compare/results.json"
BLOCK = re.compile(r"^<!-- generated: (?P<spec>.+?) -->\n.*?^<!-- /generated -->$", re.M | re.S)
#: The metrics of the compact tables: (name in results.json, label, unit, factor from SI).
METRICS = (
    ("weighted_rms", "a_w RMS", "m/s²", 1.0),
    ("deflection_rms", "deflection RMS", "mm", 1e3),
    ("dynamic_tyre_load_rms", "tyre load RMS", "% static", 100.0),
)


def _read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _seeds(result: dict) -> str:
    seeds = result["seeds"]
    return f"{len(seeds)} roads, seeds {seeds[0]:,}-{seeds[-1]:,}"


#: The half and full car's comfort figure added to the headline table.
VIBRATION_TOTAL = ("vibration_total_value", "a_v", "m/s²", 1.0)


def headline(spec: str) -> str:
    result = _read_json(ROOT / spec if spec else COMPARE)
    scenario = result["scenarios"][0]
    rows = {
        (r["policy"], r["metric"]): r for r in result["rows"] if r["scenario"] == scenario["name"]
    }
    metrics = METRICS
    if any(metric == VIBRATION_TOTAL[0] for _, metric in rows):
        metrics = (*METRICS[:1], VIBRATION_TOTAL, *METRICS[1:])
    passive = [p["name"] for p in result["policies"] if p["kind"] == "passive"]
    shown = [passive[0], passive[len(passive) // 2], passive[-1]]
    names = [p["name"] for p in result["policies"] if p["kind"] != "passive" or p["name"] in shown]
    # the share of the clairvoyant bound's comfort gain, where the run has the bound
    bound = bound_name("comfort")
    best = rows[(bound, "weighted_rms")]["change"] if (bound, "weighted_rms") in rows else None
    body = []
    for name in names:
        cells = [name]
        for metric, _, _, factor in metrics:
            row = rows[(name, metric)]
            text = f"{row['mean'] * factor:.3g}"
            reference = row["mean"] - row["change"]
            if name != passive[0] and math.isfinite(row["change_pct"]) and reference:
                text += (
                    f" ({row['change_pct']:+.1f} ± {100 * row['change_ci95'] / reference:.1f} %)"
                )
            cells.append(text)
        if best is not None:
            cells.append(f"{round(100 * rows[(name, 'weighted_rms')]['change'] / best)} %")
        body.append(cells)
    caption = (
        f"{scenario['label']}, {scenario['episode_length']:g} s episodes, {_seeds(result)}; "
        f"mean over the roads and, in brackets, the paired change against {passive[0]} on "
        "the same roads with its 95 % interval"
    )
    header = ["policy", *(f"{label} [{unit}]" for _, label, unit, _ in metrics)]
    if best is not None:
        header.append("a_w: share of bound")
        caption += (
            "; the last column is the a_w change as a share of the comfort bound's (what a "
            "policy knowing the road could reach)"
        )
    return caption + ":\n\n" + _table(header, body)


def _paired(x: list[float], base: list[float]) -> tuple[float, float]:
    """The benchmark's paired change of x against base and its 95 % half-width, both in % of
    base's mean (as experiments/against.py gives them)."""
    change, half = paired_change(np.asarray(x), np.asarray(base))
    scale = 100 / float(np.mean(base))
    return change * scale, half * scale


def against(spec: str) -> str:
    words = spec.split()
    path = COMPARE
    if words[0].endswith(".json"):  # another run's results
        path = ROOT / words.pop(0)
    reference, *policies = words
    result = _read_json(path)
    labels = {s["name"]: s["label"] for s in result["scenarios"]}
    body = []
    for policy in policies:
        for scenario, table in result["per_seed"].items():
            if not parse_scenario(scenario).random:  # the bump has its own metrics
                continue
            cells = [policy, labels[scenario]]
            for metric, _, _, _ in METRICS:
                change, half = _paired(table[policy][metric], table[reference][metric])
                cells.append(f"{change:+.1f} ± {half:.1f} %")
            body.append(cells)
    caption = (
        f"Paired change against `{reference}` on the same roads ({_seeds(result)} per "
        "scenario), in % of its mean, with the 95 % interval:"
    )
    header = ["policy", "scenario", *(label for _, label, _, _ in METRICS)]
    return caption + "\n\n" + _table(header, body)


def _section(text: str, heading: str) -> str:
    lines = text.splitlines()
    for k, line in enumerate(lines):
        level = len(line) - len(line.lstrip("#"))
        if level and line[level:].strip() == heading:
            end = next(
                (
                    j
                    for j in range(k + 1, len(lines))
                    if 0 < len(lines[j]) - len(lines[j].lstrip("#")) <= level
                ),
                len(lines),
            )
            return "\n".join(lines[k + 1 : end])
    raise KeyError(f"no heading {heading!r}")


def copy(spec: str) -> str:
    path, _, heading = spec.partition("#")
    text = (ROOT / path).read_text()
    if heading:
        text = _section(text, heading)
    elif text.startswith("# "):
        text = text.partition("\n")[2]
    return text.strip("\n")


def evaluations(spec: str) -> str:
    with (ROOT / spec).open(newline="") as file:
        last = list(csv.DictReader(file))[-1]
    header = ["steps", "mean episode reward", "a_w RMS [m/s²]", "deflection RMS [mm]",
              "tyre load RMS [% static]"]  # fmt: skip
    row = [
        f"{int(last['timesteps']):,}",
        f"{float(last['mean_reward']):.1f}",
        f"{float(last['weighted_rms']):.4f}",
        f"{1e3 * float(last['deflection_rms']):.2f}",
        f"{100 * float(last['dynamic_tyre_load_rms']):.2f}",
    ]
    return _table(header, [row])


def collection(_: str) -> str:
    data = _read_json(ROOT / "speed/results/collection.json")
    settings = data["settings"]
    body = []
    for cars, entry in data.items():
        if cars == "settings":
            continue
        native, dummy = entry["native"], entry["dummy"]
        body.append(
            [
                cars.split()[0],
                f"{native['collection_steps_per_s']:,.0f}",
                f"{dummy['collection_steps_per_s']:,.0f}",
                f"{entry['collection_ratio']:.2f}",
                f"{entry['training_ratio']:.2f}",
                f"{native['env_step_ms']:.2f} / {dummy['env_step_ms']:.2f}",
            ]
        )
    header = ["cars", "collection, NativeVecEnv [steps/s]", "collection, DummyVecEnv [steps/s]",
              "ratio", "training ratio", "one environment step, native / Dummy [ms]"]  # fmt: skip
    caption = (
        f"`speed/results/collection.json`: {settings['timesteps']:,} steps per measurement, "
        f"median of {settings['repeats']}, torch threads: {settings['torch_threads']}:"
    )
    return caption + "\n\n" + _table(header, body)


def _number(x: float) -> str:
    return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"


def anfis_speed(_: str) -> str:
    data = _read_json(ROOT / "speed/results/anfis.json")
    body = []
    for name, figure in data["results"].items():
        spread = f"{_number(figure['min'])}-{_number(figure['max'])}" if "min" in figure else ""
        body.append([name, _number(figure["median"]), spread])
    caption = (
        f"`speed/results/anfis.json` ({data['machine']}, Python {data['python']}, torch "
        f"{data['torch']}, torch threads: {data['torch_threads']}); median and range:"
    )
    return caption + "\n\n" + _table(["measure", "median", "min-max"], body)


def sweep_speed(_: str) -> str:
    data = _read_json(ROOT / "speed/results/sweep.json")
    rates = data["steps_per_second"]
    runs = {"plain train": rates["plain"], "trial on Ray": rates["ray"]}
    body = [[name, ", ".join(f"{r:,.0f}" for r in values), f"{max(values):,.0f}"]
            for name, values in runs.items()]  # fmt: skip
    caption = (
        f"`speed/results/sweep.json`: PPO, {data['timesteps']:,} steps per run, the runs "
        f"alternating; the trial's best over the plain run's best: {data['ratio']:.3f}:"
    )
    return caption + "\n\n" + _table(["run", "steps/s, each run", "best"], body)


def body_speed(_: str) -> str:
    data = _read_json(ROOT / "speed/results/body.json")
    single = data["single env steps/s"]
    ratios = data["ratios to CartPole-v1 single-env steps/s"]
    rows = [[f"{name} single env", _number(single[name]["median"]), "steps/s"]
            for name in ("MRHalfCar-v0", "MRFullCar-v0", "CartPole-v1")]  # fmt: skip
    rows += [[f"MRFullCar-v0 vector env, N = {n}", _number(rate["median"]), "car-steps/s"]
             for n, rate in data["full car vector env car-steps/s"].items()]  # fmt: skip
    floors = {"full car single env": 0.5, "full car vector env, N = 1024": 1.0}
    rows += [[f"{name} / CartPole-v1 (floor {floors[name]:g})", f"{ratios[name]:.2f}",
              "meets" if ratios[name] >= floors[name] else "misses"]
             for name in floors if name in ratios]  # fmt: skip
    caption = "`speed/results/body.json` (`python -m speed.body --record`), medians:"
    return caption + "\n\n" + _table(["figure", "value", ""], rows)


def speed(_: str) -> str:
    data = _read_json(ROOT / "speed/results/run.json")
    body = []
    for row in data["floors"]:
        relation = ">=" if row["at least"] else "<="
        value = "not measured" if row["value"] is None else _number(row["value"])
        verdict = {True: "met", False: "**missed**", None: ""}[row["met"]]
        body.append([row["floor"], value, f"{relation} {row['bound']:g}", verdict])
    caption = (
        f"`speed/results/run.json` ({data['machine']}; CartPole-v1 at "
        f"{data['CartPole-v1 steps/s (this run)']:,.0f} steps/s through `gym.make` in the same "
        "run); medians:"
    )
    return caption + "\n\n" + _table(["floor", "measured", "bound", ""], body)


GENERATORS: dict[str, Callable[[str], str]] = {
    "headline": headline,
    "against": against,
    "copy": copy,
    "evaluations": evaluations,
    "collection": collection,
    "anfis-speed": anfis_speed,
    "speed": speed,
    "sweep-speed": sweep_speed,
    "body-speed": body_speed,
}


def render(spec: str) -> str:
    kind, _, rest = spec.partition(" ")
    if kind not in GENERATORS:
        raise KeyError(f"unknown generated block {spec!r}; the kinds are {sorted(GENERATORS)}")
    return GENERATORS[kind](rest.strip())


def rewrite(text: str) -> str:
    """``text`` with every generated block made anew."""

    def block(match: re.Match) -> str:
        spec = match["spec"]
        return f"<!-- generated: {spec} -->\n\n{render(spec)}\n\n<!-- /generated -->"

    return BLOCK.sub(block, text)


def targets() -> list[Path]:
    return sorted({p for pattern in TARGETS for p in ROOT.glob(pattern)})


def stale() -> list[Path]:
    """The files whose generated blocks differ from what the results files give."""
    return [path for path in targets() if rewrite(path.read_text()) != path.read_text()]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check; exit 1 if stale")
    args = parser.parse_args(argv)
    if args.check:
        files = stale()
        for path in files:
            print(
                f"{path.relative_to(ROOT)}: generated tables differ from the results files; "
                "run python docs/tables.py",
                file=sys.stderr,
            )
        return 1 if files else 0
    for path in targets():
        text = path.read_text()
        new = rewrite(text)
        if new != text:
            path.write_text(new)
            print(f"rewrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
