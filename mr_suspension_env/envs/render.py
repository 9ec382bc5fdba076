"""Draw a quarter car as an RGB array with matplotlib (Agg): body, spring-damper, wheel, road."""

from __future__ import annotations

import numpy as np

from mr_suspension_env.envs.batch import QuarterCarBatch

EXAGGERATION = 3.0  # vertical motions are drawn three times larger than life


def draw(
    config, batch: QuarterCarBatch, index: int, size: tuple[int, int] = (400, 400)
) -> np.ndarray:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    x = batch.x[index]
    t = batch.time[index]
    ahead = np.linspace(-1.5, 1.5, 121)
    speed = getattr(config.road, "speed", None)
    times = t + ahead / speed if speed else np.full_like(ahead, t)
    road = EXAGGERATION * config.road.elevation(np.maximum(times, 0.0))
    wheel = 0.32 + EXAGGERATION * x[2]
    body = 0.95 + EXAGGERATION * x[0]
    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-1.5, 1.5)
    ax.set_ylim(-0.3, 1.5)
    ax.axis("off")
    ax.fill_between(ahead, -0.3, road, color="0.55")
    ax.add_patch(Circle((0, wheel), 0.3, color="0.15"))
    ax.add_patch(Circle((0, wheel), 0.12, color="0.7"))
    ax.add_patch(Rectangle((-0.8, body), 1.6, 0.35, color="tab:blue"))
    top, bottom = body, wheel + 0.12
    coil = np.linspace(bottom, top, 41)
    ax.plot(-0.25 + 0.07 * np.sign(np.sin(np.arange(41) * np.pi / 2)), coil, color="k", lw=1.5)
    middle = 0.5 * (top + bottom)
    ax.add_patch(Rectangle((0.18, bottom), 0.14, middle - bottom, color="tab:orange"))
    ax.plot([0.25, 0.25], [middle - 0.05, top], color="k", lw=3)
    share = batch.current[index] / config.damper.current_range[1]
    ax.text(-1.45, 1.4, f"t = {t:5.2f} s   I = {batch.current[index]:.2f} A", fontsize=10)
    ax.add_patch(Rectangle((0.5, 1.38), 0.9 * share, 0.06, color="tab:red"))
    canvas.draw()
    image = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return image
