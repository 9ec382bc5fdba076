"""The benchmark: every policy on the same roads, against the passive frontier.

The protocol (what ``mr-suspension compare`` runs):

* Road seeds: evaluation uses seeds from :data:`EVALUATION_SEEDS_FROM` (1,000,000) up; tuning
  controllers and training agents use seeds below it, so no evaluation sees a road that a
  policy was tuned or trained on.
* Scenarios (:data:`SCENARIOS`): ISO 8608 class C at 20 m/s (the headline), class B at 30
  m/s, class D at 10 m/s and a 50 mm bump at 10 m/s.
* Policies: the passive frontier (constant currents), the classical controllers reading the
  Kalman estimate from noisy sensors (``observation="kalman"``), LQR on the true state as a
  reference (its name says ``[privileged]``), and any trained agent.
* Paired: all policies of a scenario ride one native vector environment, one car per (policy,
  seed); cars with the same seed see the same road and the same sensor noise. Differences
  against 0 A are taken seed by seed before averaging. Every mean and every change carries
  a 95 % Student-t interval over the seeds.
* The passive frontier of the headline scenario: the mean (comfort C, deflection D, tyre load
  T) of each constant current, C the Wk-weighted RMS body acceleration, D the RMS deflection
  and T the RMS dynamic tyre load. D_f(C) and T_f(C) interpolate linearly between the passive
  points sorted by C, C_f(D) between them sorted by D. A policy with means (C, D, T) has the
  frontier gains 1 - D / D_f(C), 1 - T / T_f(C) (less deflection or tyre load than passive at
  the same comfort) and 1 - C / C_f(D) (better comfort than passive at the same deflection);
  positive beats passive. Outside the frontier's range the nearest end is used and the row
  says so (``outside``). Every constant current lies on the curve, so its gain is 0.
* On the bump (a deterministic road; the seeds vary the sensor noise only) the peak body
  acceleration and the settling time matter more than RMS values: the settling time is the
  time from the wheel reaching the bump until the body acceleration last exceeds
  :data:`SETTLE_FRACTION` of its peak.
* Transmissibility: the body acceleration over the road's on sine roads of
  ``amplitude`` [m] (:func:`mr_suspension_env.frequency.transmissibility_at`), one car per
  policy per frequency.

A policy is anything with ``predict(obs, deterministic=True) -> (action, state)`` working on a
batch, built for an environment by a factory (:class:`Policy`); the controllers of this package
and Stable-Baselines3 models both qualify.
"""

from __future__ import annotations

import csv
import functools
import json
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from controllers.evaluate import Policy, run_policies
from controllers.lqr import LQR
from controllers.semi_active import (
    ADD,
    SHADD,
    Constant,
    Groundhook,
    HybridSkyGround,
    Skyhook,
    SkyhookOnOff,
)
from mr_suspension_env.frequency import sine_schedule, transmissibility_at
from mr_suspension_env.roads import Road, make_road
from mr_suspension_env.roads.iso8608 import ISO8608_CLASSES

#: The first evaluation road seed; tuning and training seeds lie below it.
EVALUATION_SEEDS_FROM = 1_000_000
#: The passive frontier's constant currents [A].
PASSIVE_CURRENTS = tuple(round(0.1 * k, 1) for k in range(9))
#: The settling band on the bump: a fraction of the peak body acceleration.
SETTLE_FRACTION = 0.05
#: The metrics of the table, in order, with a short label and the unit they are shown in
#: (value multiplied by the factor).
METRICS: dict[str, tuple[str, str, float]] = {
    "weighted_rms": ("a_w RMS", "m/s^2", 1.0),
    "vdv": ("VDV", "m/s^1.75", 1.0),
    "deflection_rms": ("deflection RMS", "mm", 1e3),
    "deflection_max": ("deflection max", "mm", 1e3),
    "dynamic_tyre_load_rms": ("tyre load RMS", "% static", 100.0),
    "tyre_lift_offs": ("lift-offs", "count", 1.0),
    "bump_stop_contacts": ("bump-stop contacts", "count", 1.0),
    "coil_power_mean": ("coil power", "W", 1.0),
    "out_of_domain_share": ("outside model domain", "%", 100.0),
}
#: Metrics of the bump scenario added to the table.
BUMP_METRICS: dict[str, tuple[str, str, float]] = {
    "peak_body_acceleration": ("peak |a_s|", "m/s^2", 1.0),
    "settling_time": ("settling time", "s", 1.0),
}
#: Sine runs of the transmissibility: settle for 3 periods and at least 2 s, measure 3 periods
#: (the body mode's envelope decays with a time constant of about 1 s at 0 A).
SINE_SCHEDULE = (3, 3, 2.0)
#: The frontier's quantities.
COMFORT, DEFLECTION, TYRE = "weighted_rms", "deflection_rms", "dynamic_tyre_load_rms"


@dataclass(frozen=True)
class Scenario:
    """A road and speed to evaluate on. ``road`` is an ISO 8608 class letter or the name of
    a deterministic road (``bump``, ``pothole``)."""

    road: str
    speed: float
    episode_length: float

    @property
    def name(self) -> str:
        return f"{self.road}@{self.speed:g}"

    @property
    def random(self) -> bool:
        return self.road in ISO8608_CLASSES

    @property
    def label(self) -> str:
        road = f"ISO 8608 class {self.road}" if self.random else f"a {self.road}"
        return f"{road} at {self.speed:g} m/s"

    def env_kwargs(self) -> dict[str, Any]:
        if self.random:
            return {
                "road": "iso8608",
                "road_class": self.road,
                "speed": self.speed,
                "episode_length": self.episode_length,
            }
        return {"road": self.road, "speed": self.speed, "episode_length": self.episode_length}


def parse_scenario(text: str, episode_length: float = 20.0) -> Scenario:
    """``C@20`` (ISO 8608 class C at 20 m/s, for ``episode_length`` s), ``bump@10`` or
    ``pothole@10`` (4 s: the event at 0.5 s and the settling after it)."""
    road, sep, speed_text = text.partition("@")
    road = road.strip()
    road = road.upper() if len(road) == 1 else road.lower()
    try:
        speed = float(speed_text)
    except ValueError:
        speed = math.nan
    if not sep or not (math.isfinite(speed) and speed > 0):
        raise ValueError(
            f"a scenario is ROAD@SPEED with a speed in m/s > 0, e.g. C@20; got {text!r}"
        )
    if road in ISO8608_CLASSES:
        return Scenario(road, speed, episode_length)
    if road in ("bump", "pothole"):
        return Scenario(road, speed, 4.0)
    raise ValueError(
        f"unknown road {road!r} in scenario {text!r}; choose an ISO 8608 class "
        f"{'/'.join(ISO8608_CLASSES)} or bump or pothole"
    )


#: The default scenarios; the first is the headline.
SCENARIOS = ("C@20", "B@30", "D@10", "bump@10")


def passive_policies(currents: Iterable[float] = PASSIVE_CURRENTS) -> list[Policy]:
    return [
        Policy(
            f"{c:.1f} A",
            lambda env, c=c: Constant(env, c),
            kind="passive",
            parameters={"current": c},
        )
        for c in currents
    ]


#: The classical controllers by command-line name: (class, keyword arguments). Their gains
#: are the defaults tuned by experiments/tune_controllers.py on seeds 0-15.
CONTROLLERS: dict[str, tuple[type, dict[str, Any]]] = {
    "skyhook-on-off": (SkyhookOnOff, {}),
    "skyhook": (Skyhook, {}),
    "groundhook": (Groundhook, {}),
    "hybrid": (HybridSkyGround, {}),
    "add": (ADD, {}),
    "sh-add": (SHADD, {}),
    "lqr": (LQR, {}),
    "lqr-continuous": (LQR, {"mapping": "continuous"}),
}
#: The reference on the true state (not what a car can measure).
REFERENCE = "lqr"


def controller_policies(names: Iterable[str], reference: bool = True) -> list[Policy]:
    """The named controllers on the Kalman estimate, and (``reference``) LQR on the true
    state."""
    out = []
    for name in names:
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}; choose from {list(CONTROLLERS)}")
        cls, kwargs = CONTROLLERS[name]
        out.append(
            Policy(name, lambda env, cls=cls, kw=kwargs: cls(env, **kw), parameters=dict(kwargs))
        )
    if reference:
        cls, kwargs = CONTROLLERS[REFERENCE]
        out.append(
            Policy(
                f"{REFERENCE} [privileged]",
                lambda env: cls(env, **kwargs),
                observation="privileged",
                kind="reference",
            )
        )
    return out


# ---------------------------------------------------------------------- running the policies
def ride(
    scenario: Scenario,
    policies: Sequence[Policy],
    seeds: Sequence[int],
    progress: Callable[[int], None] = lambda steps: None,
    **env_kwargs: Any,
) -> tuple[dict[str, dict[str, np.ndarray]], tuple[np.ndarray, dict[str, np.ndarray]] | None]:
    """Episode metrics of every policy on every seed of ``scenario``: {policy name: {metric:
    array over seeds}}, and on a deterministic road (a bump) the peak body acceleration, the
    settling time and the time series of the first seed (times, {policy: body acceleration})
    (None on a random road). ``progress(car_steps)`` is called after each step."""
    event = not scenario.random
    metrics, times, series = run_policies(
        policies, seeds, event, progress, **scenario.env_kwargs(), **env_kwargs
    )
    if not event:
        return metrics, None
    arrival = make_road(scenario.road, speed=scenario.speed).start / scenario.speed
    for name, accel in series.items():
        accel = np.abs(accel)  # (steps, seeds)
        peak = accel.max(axis=0)
        last = len(times) - 1 - np.argmax((accel > SETTLE_FRACTION * peak)[::-1], axis=0)
        metrics[name] |= {"peak_body_acceleration": peak, "settling_time": times[last] - arrival}
    return metrics, (times, {name: accel[:, 0] for name, accel in series.items()})


class SineBank(Road):
    """Car k rides z_r = amplitude sin(2 pi f t) with f = frequencies[k % len(frequencies)]
    [Hz]: a frequency response of many cars in one vector environment. The environment
    samples a road that is not one of the core's own forms in numpy, on the times of all its
    cars at once (shape (cars, K)), so the frequency can vary along the first axis."""

    name = "sine-bank"

    def __init__(self, amplitude: float, frequencies: Sequence[float]) -> None:
        self.amplitude = float(amplitude)
        self.omega = 2 * math.pi * np.asarray(frequencies, dtype=float)

    def _omega(self, t: np.ndarray) -> np.ndarray:
        if t.ndim != 2:
            raise ValueError(f"SineBank is sampled on (cars, K) times; got shape {t.shape}")
        return np.resize(self.omega, t.shape[0])[:, None]

    def elevation(self, t: Any) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return self.amplitude * np.sin(self._omega(t) * t)

    def velocity(self, t: Any) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        omega = self._omega(t)
        return self.amplitude * omega * np.cos(omega * t)


def transmissibility(
    policies: Sequence[Policy],
    frequencies: Sequence[float],
    amplitude: float = 0.002,
    seed: int = EVALUATION_SEEDS_FROM,
    progress: Callable[[int], None] = lambda steps: None,
    **env_kwargs: Any,
) -> dict[str, np.ndarray]:
    """|a_s / (-(2 pi f)^2 z_r)| of each policy at each frequency [Hz] on sine roads of
    ``amplitude`` [m]: {policy name: array over frequencies}. All frequencies run at once, one
    car each, for the lowest frequency's schedule (:data:`SINE_SCHEDULE`); each is measured
    over its own last whole periods."""
    dt = env_kwargs.get("control_period", 0.01)
    schedules = [sine_schedule(f, dt, *SINE_SCHEDULE) for f in frequencies]
    n_total = max(total for total, _ in schedules)
    road = SineBank(amplitude, frequencies)  # car k * len(frequencies) + j: frequency j
    _, times, series = run_policies(
        policies,
        [seed] * len(frequencies),
        True,
        progress,
        road=road,
        episode_length=n_total * dt,
        **env_kwargs,
    )
    out = {}
    for name, accel in series.items():
        out[name] = np.array(
            [
                abs(transmissibility_at(times[-measure:], accel[-measure:, j], f, amplitude))
                for j, (f, (_, measure)) in enumerate(zip(frequencies, schedules, strict=True))
            ]
        )
    return out


# ------------------------------------------------------------------------------ statistics
def interval(x: np.ndarray) -> tuple[float, float]:
    """Mean and the half-width of its 95 % Student-t interval (0 for one sample or no
    spread)."""
    x = np.asarray(x, dtype=float)
    mean = float(x.mean())
    if x.size < 2:
        return mean, math.nan
    return mean, float(_t975(x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))


@functools.cache
def _t975(dof: int) -> float:
    return float(stats.t.ppf(0.975, dof))


def paired_change(x: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """Mean of the seed-by-seed difference x - reference and its 95 % half-width."""
    return interval(np.asarray(x, dtype=float) - np.asarray(reference, dtype=float))


def frontier_gains(
    passive: Sequence[tuple[float, float, float]], point: tuple[float, float, float]
) -> dict[str, Any]:
    """Frontier gains of a policy with means ``point`` = (C, D, T) against the passive
    points (C, D, T) (see the module docstring)."""
    c, d, t = (np.asarray(v, dtype=float) for v in zip(*passive, strict=True))
    by_c, by_d = np.argsort(c), np.argsort(d)
    pc, pd, pt = point
    outside = []
    if not c.min() <= pc <= c.max():
        outside.append("comfort")
    if not d.min() <= pd <= d.max():
        outside.append("deflection")
    return {
        "deflection_gain": 1.0 - pd / float(np.interp(pc, c[by_c], d[by_c])),
        "tyre_load_gain": 1.0 - pt / float(np.interp(pc, c[by_c], t[by_c])),
        "comfort_gain": 1.0 - pc / float(np.interp(pd, d[by_d], c[by_d])),
        "outside": outside,
    }


@dataclass
class Result:
    """Everything a comparison measured: the per-seed metrics of every scenario and policy,
    the transmissibility and the bump time series."""

    scenarios: list[Scenario]
    policies: list[Policy]
    seeds: list[int]
    metrics: dict[str, dict[str, dict[str, np.ndarray]]]  # scenario -> policy -> metric
    frequencies: list[float] = field(default_factory=list)
    transmissibility: dict[str, np.ndarray] = field(default_factory=dict)
    bump: tuple[np.ndarray, dict[str, np.ndarray]] | None = None
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def headline(self) -> Scenario:
        return self.scenarios[0]

    @property
    def reference(self) -> str:
        """The policy changes are measured against: 0 A."""
        return passive_policies([0.0])[0].name

    def metric_names(self, scenario: Scenario) -> list[str]:
        extra = [] if scenario.random else list(BUMP_METRICS)
        return [*METRICS, *extra]

    def change(self, scenario: str, policy: str, metric: str) -> tuple[float, float, float]:
        """The paired change of ``metric`` of ``policy`` against 0 A on the roads of
        ``scenario``, its 95 % half-width, and 0 A's mean (to express them in %)."""
        table = self.metrics[scenario]
        base = table[self.reference][metric]
        change, half = paired_change(table[policy][metric], base)
        return change, half, float(np.mean(base))

    def rows(self) -> list[dict[str, Any]]:
        """One row per (scenario, policy, metric): mean, its interval, the paired change
        against 0 A, its interval and the change in % of 0 A's mean (all in SI units)."""
        out = []
        for scenario in self.scenarios:
            table = self.metrics[scenario.name]
            base = table.get(self.reference)
            for policy in self.policies:
                for metric in self.metric_names(scenario):
                    values = table[policy.name][metric]
                    mean, half = interval(values)
                    row = {
                        "scenario": scenario.name,
                        "policy": policy.name,
                        "kind": policy.kind,
                        "metric": metric,
                        "mean": mean,
                        "ci95": half,
                    }
                    if base is not None:
                        change, change_half, ref = self.change(scenario.name, policy.name, metric)
                        row |= {
                            "change": change,
                            "change_ci95": change_half,
                            "change_pct": 100 * change / ref if ref else math.nan,
                        }
                    out.append(row)
        return out

    def frontier(self) -> dict[str, dict[str, Any]]:
        """Frontier gains of every policy on the headline scenario."""
        table = self.metrics[self.headline.name]
        means = {
            name: tuple(float(np.mean(table[name][m])) for m in (COMFORT, DEFLECTION, TYRE))
            for name in table
        }
        passive = [means[p.name] for p in self.policies if p.kind == "passive"]
        if len(passive) < 2:
            return {}
        return {p.name: frontier_gains(passive, means[p.name]) for p in self.policies}


def compare(
    scenarios: Sequence[Scenario],
    policies: Sequence[Policy],
    seeds: Sequence[int],
    frequencies: Sequence[float] = (),
    amplitude: float = 0.002,
    progress: Any = None,
    **env_kwargs: Any,
) -> Result:
    """Run every policy on every scenario and seed, and the transmissibility at
    ``frequencies`` (sine roads of ``amplitude`` [m]); the bump time series is the first
    deterministic scenario's, first seed.
    ``progress`` is a tqdm-like object (``update(n)``) or None."""
    if not scenarios:
        raise ValueError("need at least one scenario")
    names = [p.name for p in policies]
    if len(set(names)) != len(names):
        raise ValueError(f"policy names must be unique; got {names}")
    low = [s for s in seeds if s < EVALUATION_SEEDS_FROM]
    if low:
        raise ValueError(
            f"evaluation seeds start at {EVALUATION_SEEDS_FROM} (lower ones tune controllers "
            f"and train agents); got {low[:3]}"
        )
    tick = progress.update if progress is not None else (lambda steps: None)
    metrics, bump = {}, None
    for scenario in scenarios:
        metrics[scenario.name], series = ride(scenario, policies, seeds, tick, **env_kwargs)
        bump = bump or series
    result = Result(
        list(scenarios),
        list(policies),
        [int(s) for s in seeds],
        metrics,
        bump=bump,
        settings={"amplitude_m": amplitude},
    )
    if frequencies:
        result.frequencies = [float(f) for f in frequencies]
        result.transmissibility = transmissibility(
            policies, frequencies, amplitude, progress=tick, **env_kwargs
        )
    return result


def work(
    scenarios: Sequence[Scenario],
    policies: Sequence[Policy],
    seeds: Sequence[int],
    frequencies: Sequence[float],
    control_period: float = 0.01,
) -> int:
    """The car-steps :func:`compare` takes (for a progress bar)."""
    steps = sum(
        round(s.episode_length / control_period) * len(policies) * len(seeds) for s in scenarios
    )
    if frequencies:
        longest = max(sine_schedule(f, control_period, *SINE_SCHEDULE)[0] for f in frequencies)
        steps += longest * len(frequencies) * len(policies)
    return steps


# ------------------------------------------------------------------------------ the outputs
#: The columns of the terminal summary (the Markdown file has every metric).
SUMMARY = (
    "weighted_rms",
    "deflection_rms",
    "dynamic_tyre_load_rms",
    "deflection_max",
    "coil_power_mean",
    "peak_body_acceleration",
    "settling_time",
)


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
    units = {**METRICS, **BUMP_METRICS}
    rows = {(r["scenario"], r["policy"], r["metric"]): r for r in result.rows()}
    out = []
    for scenario in result.scenarios:
        names = [m for m in result.metric_names(scenario) if metrics is None or m in metrics]
        body = [["policy", *(f"{units[m][0]} [{units[m][1]}]" for m in names)]]
        for policy in result.policies:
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
    "same roads, in % of 0 A (± its 95 % interval). Frontier gains: positive is better than "
    "the passive frontier (the constant currents) at the same comfort or deflection."
)


def markdown(result: Result) -> str:
    """Every table as Markdown."""
    lines = [
        f"Seeds {result.seeds[0]}-{result.seeds[-1]} ({len(result.seeds)} roads per "
        f"scenario); {PREAMBLE}",
        "",
    ]
    for title, body in tables(result):
        lines += [
            f"### {title}",
            "",
            "| " + " | ".join(body[0]) + " |",
            "|---" * len(body[0]) + "|",
        ]
        lines += ["| " + " | ".join(row) + " |" for row in body[1:]]
        lines.append("")
    return "\n".join(lines)


def text(result: Result) -> str:
    """The summary for a terminal: the main metrics of every scenario and the frontier gains,
    in aligned columns."""
    lines = [f"{len(result.seeds)} road seeds from {result.seeds[0]}; {PREAMBLE}", ""]
    for title, body in tables(result, SUMMARY):
        widths = [max(len(row[k]) for row in body) for k in range(len(body[0]))]
        lines.append(title)
        for row in body:
            lines.append("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)))
        lines.append("")
    return "\n".join(lines)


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
    from mr_suspension_env.envs.spec import make_config

    env = {key: settings[key] for key in ("damper", "vehicle") if key in settings}
    built = policy.make(make_config(observation=policy.observation, **env))
    own = built.parameters() if hasattr(built, "parameters") else {}
    return {**policy.parameters, **own}


def write(result: Result, folder: str | Path) -> dict[str, Path]:
    """Write results.csv, results.md, results.json and the figures into ``folder``; return
    the paths by name."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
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
    from controllers.figures import draw_all

    paths |= draw_all(result, folder)
    return paths
