"""The benchmark's figures: the passive frontier, the paired changes, the transmissibility and
the bump's time series, each as PNG and as vector PDF (matplotlib's Agg backend: no display).

One style for all (:data:`STYLE`): the policies grouped by family (:func:`family`: passive,
classical, MPC, privileged reference, agent, bound), each family one colour of Okabe and Ito's
colour-blind-safe palette and its members told apart by marker; every axis labelled with its
unit; legends outside the data.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mr_suspension_env.benchmark.protocol import COMFORT, DEFLECTION, METRICS, TYRE

if TYPE_CHECKING:
    from mr_suspension_env.benchmark.results import Result

#: The families of policies in the figures' order, with their colour (Okabe and Ito, 2008).
FAMILIES = {
    "passive": "#7f7f7f",
    "classical": "#0072B2",
    "MPC": "#009E73",
    "privileged reference": "#E69F00",
    "agent": "#D55E00",
    "bound": "#CC79A7",
}
#: The markers that tell the members of a family apart, in turn.
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h")
#: matplotlib settings of every figure.
STYLE = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.frameon": False,
    "savefig.dpi": 150,
    "pdf.fonttype": 42,  # TrueType in the PDF: text a journal's tools can edit
}


def family(policy: Any) -> str:
    """The family a policy is drawn in."""
    if policy.kind == "passive":
        return "passive"
    if policy.kind == "reference":
        return "privileged reference"
    if policy.kind in ("agent", "bound"):
        return policy.kind
    return "MPC" if "mpc" in policy.name else "classical"


def styles(result: Result) -> dict[str, dict[str, Any]]:
    """{policy: colour and marker} for every policy that is not passive."""
    out, counts = {}, dict.fromkeys(FAMILIES, 0)
    for p in result.policies:
        if p.kind == "passive":
            continue
        group = family(p)
        out[p.name] = {"color": FAMILIES[group], "marker": MARKERS[counts[group] % len(MARKERS)]}
        counts[group] += 1
    return out


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> dict[str, Path]:
    """Write the figure as PNG at ``path`` and as PDF beside it, and close it."""
    pdf = path.with_suffix(".pdf")
    fig.savefig(path, bbox_inches="tight")
    fig.savefig(pdf, bbox_inches="tight")
    _pyplot().close(fig)
    return {path.stem: path, f"{path.stem}-pdf": pdf}


def _relative(result: Result, policy: str, metric: str) -> tuple[float, float]:
    """The paired change of ``metric`` against 0 A on the headline's roads, in % of 0 A's
    mean, and its 95 % half-width."""
    change, half, ref = result.change(result.headline.name, policy, metric)
    return 100 * change / ref, 100 * half / ref


#: The frontier's panels: the figure on the y axis and its label.
FRONTIER_PANELS = ((DEFLECTION, "RMS suspension deflection"), (TYRE, "RMS dynamic tyre load"))


def frontier_figure(result: Result):
    """The frontier figure (returned, not saved): comfort against deflection and against tyre
    load on the headline scenario as paired changes against 0 A [%]. The top row holds the
    whole passive frontier (every constant current) and every policy; the bottom row zooms on
    the policies that are not a bound, where they cluster within a few per cent. The change is
    an affine map of the means, so the frontier's shape and the gains are those of the means;
    the intervals are the paired ones, which is what separates the policies."""
    plt = _pyplot()
    look = styles(result)
    passive = [p for p in result.policies if p.kind == "passive"]
    others = [p for p in result.policies if p.kind != "passive"]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, 2, figsize=(11, 8.2))
        for column, (metric, label) in enumerate(FRONTIER_PANELS):
            cx = [_relative(result, p.name, COMFORT)[0] for p in passive]
            cy = [_relative(result, p.name, metric)[0] for p in passive]
            for row, ax in enumerate(axes[:, column]):
                ax.plot(cx, cy, "-", color=FAMILIES["passive"], marker=".",
                        label="passive frontier (0-0.8 A)")  # fmt: skip
                if row == 0:
                    for p, x, y in zip(passive, cx, cy, strict=True):
                        ax.annotate(p.name, (x, y), textcoords="offset points", xytext=(4, 3),
                                    fontsize=7, color="0.35")  # fmt: skip
                for p in others:
                    (x, hx), (y, hy) = (_relative(result, p.name, COMFORT),
                                        _relative(result, p.name, metric))  # fmt: skip
                    ax.errorbar(x, y, xerr=hx, yerr=hy, ms=6, capsize=2, ls="none",
                                label=p.name, **look[p.name])  # fmt: skip
                ax.axhline(0, color="k", lw=0.5)
                ax.axvline(0, color="k", lw=0.5)
                ax.set_xlabel("Wk-weighted RMS body acceleration a_w: change against 0 A [%]")
                ax.set_ylabel(f"{label}: change against 0 A [%]")
            _zoom(axes[1, column], result, metric, [p for p in others if p.kind != "bound"])
            axes[0, column].set_title(f"{label}: the whole frontier")
            axes[1, column].set_title(f"{label}: the policies other than the bound")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5))
        fig.suptitle(f"Passive frontier and policies on {result.headline.label}: paired changes "
                     f"against 0 A over {len(result.seeds)} roads (95 % intervals; lower is "
                     "better)")  # fmt: skip
        fig.tight_layout()
    return fig


def _zoom(ax, result: Result, metric: str, policies: list) -> None:
    """Limit ``ax`` to the policies' intervals and 0 A, with a margin."""
    xs, ys = [0.0], [0.0]
    for p in policies:
        (x, hx), (y, hy) = _relative(result, p.name, COMFORT), _relative(result, p.name, metric)
        xs += [x - hx, x + hx]
        ys += [y - hy, y + hy]
    pad_x, pad_y = 0.1 * (max(xs) - min(xs)) + 0.2, 0.1 * (max(ys) - min(ys)) + 0.2
    ax.set_xlim(min(xs) - pad_x, max(xs) + pad_x)
    ax.set_ylim(min(ys) - pad_y, max(ys) + pad_y)


def frontier(result: Result, path: Path) -> dict[str, Path]:
    return _save(frontier_figure(result), path)


#: The figures of the bar chart, one panel each.
BAR_FIGURES = ("weighted_rms", "vdv", "deflection_rms", "dynamic_tyre_load_rms")


def bars(result: Result, path: Path) -> dict[str, Path]:
    """The paired change against 0 A [%] on the headline scenario, one panel per figure (a_w,
    VDV, deflection, tyre load) with its own scale, for every policy that is not a constant
    current (those are the frontier's), with 95 % intervals."""
    plt = _pyplot()
    look = styles(result)
    others = [p for p in result.policies if p.kind != "passive"]
    y = np.arange(len(others))[::-1]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(BAR_FIGURES), sharey=True,
                                 figsize=(11, 0.32 * len(others) + 1.6))  # fmt: skip
        for ax, metric in zip(axes, BAR_FIGURES, strict=True):
            changes = [_relative(result, p.name, metric) for p in others]
            ax.barh(y, [c for c, _ in changes], xerr=[h for _, h in changes], capsize=2,
                    color=[look[p.name]["color"] for p in others])  # fmt: skip
            ax.axvline(0, color="k", lw=0.8)
            ax.set_title(METRICS[metric][0])
            ax.set_xlabel("change against 0 A [%]")
            ax.grid(axis="y", visible=False)
        axes[0].set_yticks(y, [p.name for p in others])
        fig.suptitle(f"{result.headline.label}: paired change against 0 A on the same roads "
                     "(95 % intervals; lower is better)")  # fmt: skip
        fig.tight_layout()
    return _save(fig, path)


def transmissibility(result: Result, path: Path) -> dict[str, Path]:
    """|a_s / a_r| against frequency for 0 A (on top), the hardest constant current and every
    policy that is not passive; the points are the measured frequencies."""
    plt = _pyplot()
    look = styles(result)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(8.5, 4.8))
        for p in _ends_and_others(result):
            if p.name not in result.transmissibility:  # a bound: for the scenarios only
                continue
            if p.kind == "passive":
                least = p.name == result.reference
                style = {"color": "k", "ls": "-" if least else ":", "lw": 2.2 if least else 1.4,
                         "marker": ".", "zorder": 5 if least else 3}  # fmt: skip
            else:
                style = {"lw": 1, "ms": 4, **look[p.name]}
            ax.loglog(result.frequencies, result.transmissibility[p.name], label=p.name, **style)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("body acceleration / road acceleration [-]")
        amplitude = result.settings.get("amplitude_m", float("nan"))
        ax.set_title(f"Transmissibility on sine roads of {1e3 * amplitude:g} mm (points: the "
                     f"{len(result.frequencies)} measured frequencies)")  # fmt: skip
        ax.grid(which="both", alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        fig.tight_layout()
    return _save(fig, path)


def highlighted(result: Result, scenario: Any) -> list[str]:
    """The bump's highlighted policies: the best classical law and the best MPC (the least
    peak body acceleration over the event ``scenario``), every agent and the comfort bound."""
    table = result.metrics[scenario.name]
    out = []
    for group in ("classical", "MPC"):
        members = [p.name for p in result.policies if family(p) == group]
        if members:
            out.append(min(members, key=lambda n: np.mean(table[n]["peak_body_acceleration"])))
    out += [p.name for p in result.policies if p.kind == "agent"]
    out += [p.name for p in result.policies if p.kind == "bound" and "comfort" in p.name]
    return out


def bump(result: Result, path: Path) -> dict[str, Path]:
    """The body acceleration over the bump (first seed): the whole run and the second from
    the event, 0 A and the :func:`highlighted` policies in colour, the rest faint."""
    plt = _pyplot()
    times, series = result.bump
    scenario = next(s for s in result.scenarios if not s.random)
    look, bold = styles(result), highlighted(result, scenario)
    with plt.rc_context(STYLE):
        fig, (whole, zoom) = plt.subplots(1, 2, figsize=(12, 4.4), width_ratios=(3, 2))
        for p in _ends_and_others(result):
            if p.kind == "passive":
                least = p.name == result.reference
                style = {"color": "k", "ls": "-" if least else ":", "lw": 1.8 if least else 1.2,
                         "zorder": 3}  # fmt: skip
            elif p.name in bold:
                style = {"color": look[p.name]["color"], "lw": 1.5, "zorder": 4}
            else:
                style = {"color": "0.75", "lw": 0.8, "zorder": 1}
            for ax in (whole, zoom):
                ax.plot(times, series[p.name], label=p.name if p.kind == "passive" or
                        p.name in bold else None, **style)  # fmt: skip
        zoom.plot([], [], color="0.75", lw=0.8, label="the other policies")
        reference = np.abs(series[result.reference])
        loud = np.flatnonzero(reference > 0.05 * reference.max())
        start = times[loud[0]] if loud.size else times[0]
        zoom.set_xlim(start - 0.1, start + 0.9)
        whole.set_title(f"Body acceleration over {scenario.label}")
        zoom.set_title("the first second from the event")
        for ax in (whole, zoom):
            ax.set_xlabel("time [s]")
            ax.set_ylabel("body acceleration [m/s²]")
        zoom.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
        fig.tight_layout()
    return _save(fig, path)


def _ends_and_others(result: Result) -> list:
    """The softest and hardest constant currents and every policy that is not passive."""
    passive = [p for p in result.policies if p.kind == "passive"]
    ends = [passive[0], passive[-1]] if len(passive) > 1 else passive
    return ends + [p for p in result.policies if p.kind != "passive"]


def draw_all(result: Result, folder: Path) -> dict[str, Path]:
    """Every figure the result has data for, PNG and PDF, by name (``bars``, ``bars-pdf``,
    ...)."""
    out = bars(result, folder / "bars.png")
    if any(p.kind == "passive" for p in result.policies):
        out |= frontier(result, folder / "frontier.png")
    if result.transmissibility:
        out |= transmissibility(result, folder / "transmissibility.png")
    if result.bump is not None:
        out |= bump(result, folder / "bump.png")
    return out
