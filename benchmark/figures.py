"""The benchmark's figures: the passive frontier, bars of the paired changes, the
transmissibility and the bump's time series (PNG files, drawn with matplotlib's Agg backend so
no display is needed)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mr_suspension_env.benchmark.protocol import COMFORT, DEFLECTION, METRICS, TYRE

if TYPE_CHECKING:
    from mr_suspension_env.benchmark.results import Result

#: Marker of each kind of policy.
MARKERS = {"controller": "o", "reference": "s", "agent": "*", "bound": "D"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path, rect: tuple[float, ...] | None = None) -> Path:
    """Lay the figure out, write it as PNG and close it."""
    fig.tight_layout(rect=rect)
    fig.savefig(path, dpi=130)
    _pyplot().close(fig)
    return path


def _relative(result: Result, policy: str, metric: str) -> tuple[float, float]:
    """The paired change of ``metric`` against 0 A on the headline's roads, in % of 0 A's
    mean, and its 95 % half-width."""
    change, half, ref = result.change(result.headline.name, policy, metric)
    return 100 * change / ref, 100 * half / ref


def _colours(result: Result) -> dict[str, tuple]:
    """One distinct colour per policy that is not passive, none of them grey (the passive
    references and the frontier are drawn in greys)."""
    plt = _pyplot()
    others = [p.name for p in result.policies if p.kind != "passive"]
    tab10, tab20 = plt.get_cmap("tab10"), plt.get_cmap("tab20")
    palette = [tab10(k) for k in range(10) if k != 7]  # tab10's 8th colour is grey
    palette += [tab20(k) for k in range(1, 20, 2) if k != 15]  # the light shades, grey left out
    return {name: palette[k % len(palette)] for k, name in enumerate(others)}


def _passive_style(result: Result, name: str) -> dict[str, Any]:
    """Line style of a passive reference: 0 A dashed, the highest current dotted (black)."""
    least = name == result.reference
    return {"color": "0.1", "ls": "--" if least else ":", "lw": 1.6}


def frontier(result: Result, path: Path) -> Path:
    """Comfort against deflection and against tyre load on the headline scenario, each as the
    paired change against 0 A on the same roads [%]: the constant currents as the passive
    frontier (a labelled curve), every other policy as a point with its 95 % intervals. The
    change is an affine map of the means, so the frontier's shape and the gains are those of
    the means; the intervals are the paired ones, which is what separates the policies."""

    plt = _pyplot()
    colours = _colours(result)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    passive = [p for p in result.policies if p.kind == "passive"]
    for ax, (metric, label) in zip(
        axes,
        ((DEFLECTION, "RMS suspension deflection"), (TYRE, "RMS dynamic tyre load")),
        strict=True,
    ):
        cx = [_relative(result, p.name, COMFORT)[0] for p in passive]
        cy = [_relative(result, p.name, metric)[0] for p in passive]
        ax.plot(cx, cy, "-", color="0.5", marker=".", label="passive frontier (constant current)")
        for p, x, y in zip(passive, cx, cy, strict=True):
            ax.annotate(
                p.name, (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7, color="0.35"
            )
        shown = [(0.0, 0.0)]  # what the axes must hold: 0 A, the policies, the next passive
        for p in result.policies:
            if p.kind == "passive":
                continue
            (x, hx), (y, hy) = _relative(result, p.name, COMFORT), _relative(result, p.name, metric)
            shown += [(x - hx, y - hy), (x + hx, y + hy)]
            ax.errorbar(
                x,
                y,
                xerr=hx,
                yerr=hy,
                fmt=MARKERS.get(p.kind, "o"),
                ms=6,
                capsize=2,
                color=colours[p.name],
                label=p.name,
            )
        _zoom(ax, shown, list(zip(cx, cy, strict=True)))
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("Wk-weighted RMS body acceleration: change against 0 A [%]")
        ax.set_ylabel(f"{label}: change against 0 A [%]")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=8)
    fig.suptitle(
        f"Passive frontier and controllers on {result.headline.label}: paired changes "
        f"against 0 A over {len(result.seeds)} roads\n(95 % intervals; lower is better; the "
        f"frontier may continue to {passive[-1].name} off the axes)",
        fontsize=10,
    )
    return _save(fig, path, rect=(0, 0, 0.82, 1))


def _zoom(ax, points: list[tuple[float, float]], passive: list[tuple[float, float]]) -> None:
    """Limit the axes to ``points`` and the passive points up to the first one beyond them in
    comfort, so that the policies near 0 A are not lost at the scale of the whole frontier
    (which continues off the axes)."""
    right = max(x for x, _ in points)
    beyond = [pt for pt in passive if pt[0] > right]
    keep = [*points, *(pt for pt in passive if pt[0] <= right), *beyond[:1]]
    xs, ys = [x for x, _ in keep], [y for _, y in keep]
    pad_x, pad_y = 0.08 * (max(xs) - min(xs)) + 0.2, 0.08 * (max(ys) - min(ys)) + 0.2
    ax.set_xlim(min(xs) - pad_x, max(xs) + pad_x)
    ax.set_ylim(min(ys) - pad_y, max(ys) + pad_y)


def bars(result: Result, path: Path) -> Path:
    """The paired change against 0 A [%] of comfort, VDV, deflection and tyre load on the
    headline scenario, with 95 % intervals, for every policy that is not a constant current
    (those are in the frontier figure)."""

    plt = _pyplot()
    shown = ["weighted_rms", "vdv", "deflection_rms", "dynamic_tyre_load_rms"]
    others = [p for p in result.policies if p.kind != "passive"]
    fig, ax = plt.subplots(figsize=(max(7.0, 0.8 * len(others) + 2), 4.4))
    width = 0.8 / len(shown)
    x = np.arange(len(others))
    for j, metric in enumerate(shown):
        changes = [_relative(result, p.name, metric) for p in others]
        ax.bar(
            x + (j - (len(shown) - 1) / 2) * width,
            [c for c, _ in changes],
            width,
            yerr=[h for _, h in changes],
            capsize=2,
            label=METRICS[metric][0],
        )
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, [p.name for p in others], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("paired change against 0 A [%] (lower is better)")
    ax.set_title(f"{result.headline.label}: change against 0 A on the same roads (95 % intervals)")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)


def transmissibility(result: Result, path: Path) -> Path:
    """|a_s / a_r| against frequency for every policy (passive ends and controllers)."""
    plt = _pyplot()
    colours = _colours(result)
    fig, ax = plt.subplots(figsize=(8.5, 4.8))
    for p in _ends_and_others(result):
        if p.name not in result.transmissibility:  # a bound: recorded for the scenarios only
            continue
        style = _passive_style(result, p.name) if p.kind == "passive" else {
            "color": colours[p.name], "ls": "-", "lw": 1
        }  # fmt: skip
        ax.loglog(result.frequencies, result.transmissibility[p.name], marker=".", label=p.name,
                  **style)  # fmt: skip
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("body acceleration / road acceleration [-]")
    amplitude = result.settings.get("amplitude_m", float("nan"))
    ax.set_title(f"Transmissibility on sine roads of {1e3 * amplitude:g} mm")
    ax.grid(which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, path)


def bump(result: Result, path: Path) -> Path:
    """The body acceleration of every policy over the bump (first seed): the whole run, and
    the second around the event, the legend beside them."""
    plt = _pyplot()
    times, series = result.bump
    colours = _colours(result)
    fig, (whole, zoom) = plt.subplots(1, 2, figsize=(12, 4.4), width_ratios=(3, 2))
    for p in _ends_and_others(result):
        style = _passive_style(result, p.name) if p.kind == "passive" else {
            "color": colours[p.name], "ls": "-", "lw": 1
        }  # fmt: skip
        for ax in (whole, zoom):
            ax.plot(times, series[p.name], label=p.name, **style)
    scenario = next(s for s in result.scenarios if not s.random)
    loud = np.flatnonzero(
        np.abs(series[result.reference]) > 0.05 * np.abs(series[result.reference]).max()
    )
    start = times[loud[0]] if loud.size else times[0]
    zoom.set_xlim(start - 0.1, start + 0.9)
    whole.set_title(f"Body acceleration over {scenario.label}")
    zoom.set_title("the first second from the event")
    for ax in (whole, zoom):
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    whole.set_ylabel("body acceleration [m/s²]")
    zoom.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, path)


def _ends_and_others(result: Result) -> list:
    """The softest and hardest constant currents and every policy that is not passive."""
    passive = [p for p in result.policies if p.kind == "passive"]
    ends = [passive[0], passive[-1]] if len(passive) > 1 else passive
    return ends + [p for p in result.policies if p.kind != "passive"]


def draw_all(result: Result, folder: Path) -> dict[str, Path]:
    """Every figure the result has data for, by name."""
    out = {"bars": bars(result, folder / "bars.png")}
    if any(p.kind == "passive" for p in result.policies):
        out["frontier"] = frontier(result, folder / "frontier.png")
    if result.transmissibility:
        out["transmissibility"] = transmissibility(result, folder / "transmissibility.png")
    if result.bump is not None:
        out["bump"] = bump(result, folder / "bump.png")
    return out
