"""Reproduce the damper characterisation of the seed paper with the package's models.

Writes to ``experiments/results/``:

* ``paper_loops.png``: force-displacement and force-velocity loops like the paper's Figs. 5-8
  (0.5-1.5 Hz at 0 A, and 0-0.8 A at 0.5 Hz, 25 mm), ANFIS solid, identified LuGre dashed;
* ``force_map.png``: the raw published network beside the damper used in simulation, at 0.8 A;
* ``paper_tables.md``: peak forces, and the relative error (eq. 8) of the LuGre models against
  the ANFIS in the form of Table 4, beside the paper's numbers.

    python experiments/reproduce_paper.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from paper_table4 import FREQUENCIES, PAPER_ANFIS, PAPER_LUGRE, TABLE_CURRENTS, markdown_rows

from mr_suspension_env.dampers import AnfisDamper, DamperModel, LuGreDamper, relative_error
from mr_suspension_env.engine.rig import steady_loop

RESULTS = Path(__file__).resolve().parent / "results"
X = 0.025  # m


def loops(damper: DamperModel, frequency: float, currents) -> tuple[np.ndarray, ...]:
    """Steady 25 mm loop(s): d [mm], v [mm/s], F [kN] with currents on the last axis."""
    d, v, force = steady_loop(damper, X, frequency, np.asarray(currents, dtype=float), substeps=2)
    return 1e3 * d, 1e3 * v, 1e-3 * force


def relative_error_table(model: DamperModel, reference: AnfisDamper) -> np.ndarray:
    """RE [%] of ``model`` against ``reference`` at FREQUENCIES x TABLE_CURRENTS."""
    table = np.empty((len(FREQUENCIES), len(TABLE_CURRENTS)))
    for r, f in enumerate(FREQUENCIES):
        _, _, ref = loops(reference, f, TABLE_CURRENTS)
        _, _, mod = loops(model, f, TABLE_CURRENTS)
        table[r] = [100 * relative_error(ref[:, c], mod[:, c]) for c in range(len(TABLE_CURRENTS))]
    return table


def plot_loops(anfis: AnfisDamper, lugre: LuGreDamper, path: Path) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
    cases = [
        ([(f, 0.0) for f in FREQUENCIES], "f = {f:.2f} Hz", "0 A, 0.50-1.50 Hz (Figs. 5-6)"),
        (
            [(0.5, i) for i in np.arange(0, 0.81, 0.2)],
            "I = {i:.1f} A",
            "0.50 Hz, 0-0.8 A (Figs. 7-8)",
        ),
    ]
    for row, (points, label, title) in enumerate(cases):
        colours = plt.cm.viridis(np.linspace(0, 0.9, len(points)))
        for (f, i), colour in zip(points, colours, strict=True):
            d, v, force = loops(anfis, f, [i])
            dl, vl, fl = loops(lugre, f, [i])
            for col, (x, xl) in enumerate(((d, dl), (v, vl))):
                axes[row, col].plot(x, force[:, 0], color=colour, label=label.format(f=f, i=i))
                axes[row, col].plot(xl, fl[:, 0], color=colour, linestyle="--", linewidth=0.9)
        axes[row, 0].set_xlabel("displacement [mm]")
        axes[row, 1].set_xlabel("velocity [mm/s]")
        for ax in axes[row]:
            ax.set_ylabel("force [kN]")
            ax.set_title(title)
            ax.grid(alpha=0.3)
        axes[row, 0].legend(fontsize=8)
    fig.suptitle("25 mm loops: ANFIS (solid) and identified LuGre (dashed)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_force_map(anfis: AnfisDamper, path: Path, current: float = 0.8) -> None:
    d = np.linspace(-0.04, 0.04, 321)
    v = np.linspace(-0.5, 0.5, 321)
    dd, vv = np.meshgrid(d, v)
    raw = anfis.network_force(1e3 * dd, 1e3 * vv, current)
    model = 1e-3 * anfis.force(dd, vv, current)
    theta = np.linspace(0, 2 * np.pi, 400)
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for ax, values, title in (
        (axes[0], raw, f"raw published network (range {raw.min():.0f} to {raw.max():.0f} kN)"),
        (axes[1], model, "damper used in simulation"),
    ):
        mesh = ax.pcolormesh(
            1e3 * d, 1e3 * v, values, cmap="RdBu_r", vmin=-5, vmax=5, shading="auto"
        )
        for peak, name in (
            (anfis.domain.velocity_inner, "0.5 Hz"),
            (anfis.domain.velocity_outer, "1.5 Hz"),
        ):
            ax.plot(1e3 * X * np.cos(theta), 1e3 * peak * np.sin(theta), "k", linewidth=0.8)
            ax.annotate(
                name, (0, 1e3 * peak), textcoords="offset points", xytext=(4, 3), fontsize=8
            )
        ax.set_xlabel("displacement [mm]")
        ax.set_title(title, fontsize=10)
    axes[0].set_ylabel("velocity [mm/s]")
    fig.colorbar(mesh, ax=axes, label=f"force at {current} A [kN] (colour clipped at +-5 kN)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def main() -> None:
    RESULTS.mkdir(exist_ok=True)
    anfis = AnfisDamper.from_paper()
    lugre = LuGreDamper.identified()
    printed = LuGreDamper.from_paper()
    plot_loops(anfis, lugre, RESULTS / "paper_loops.png")
    plot_force_map(anfis, RESULTS / "force_map.png")

    currents = np.round(np.arange(0, 0.81, 0.1), 1)
    peaks = []
    for f in (0.5, 1.0, 1.5):
        _, _, fa = loops(anfis, f, currents)
        _, _, fl = loops(lugre, f, currents)
        peaks.append((f, fa.max(axis=0), fl.max(axis=0)))
    peak_rows = [
        [f"{i:.1f}"] + [f"{pa[k]:.2f} / {pl[k]:.2f}" for _, pa, pl in peaks]
        for k, i in enumerate(currents)
    ]
    ratio = peaks[0][1][-1] / peaks[0][1][0]

    identified = relative_error_table(lugre, anfis)
    as_printed = relative_error_table(printed, anfis)
    summary = (
        f"identified LuGre vs ANFIS: mean {identified.mean():.2f} %, max {identified.max():.2f} % "
        f"(paper's LuGre vs measurements: mean {PAPER_LUGRE.mean():.2f} %, "
        f"max {PAPER_LUGRE.max():.2f} %; paper's ANFIS vs measurements: "
        f"mean {PAPER_ANFIS.mean():.2f} %, max {PAPER_ANFIS.max():.2f} %). "
        f"Table 3 as printed vs ANFIS: mean {as_printed.mean():.1f} %, "
        f"range {as_printed.min():.1f}-{as_printed.max():.1f} %."
    )
    text = "\n\n".join(
        [
            "# Damper characterisation (generated by `python experiments/reproduce_paper.py`)",
            "## Peak force [kN] on 25 mm loops, ANFIS / identified LuGre",
            markdown_table(["I [A]", "0.5 Hz", "1.0 Hz", "1.5 Hz"], peak_rows),
            f"MR effect at 0.5 Hz (ANFIS peak at 0.8 A over 0 A): {ratio:.2f}",
            "## Relative error (eq. 8) of the LuGre model, % (form of Table 4)",
            "'ours': identified LuGre against the published ANFIS; 'paper': the paper's LuGre "
            "against its measurements.",
            "\n".join(markdown_rows(identified, PAPER_LUGRE)),
            summary,
        ]
    )
    (RESULTS / "paper_tables.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
