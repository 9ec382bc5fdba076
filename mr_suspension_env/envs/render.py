"""Draw a quarter car as an RGB array with matplotlib (Agg): body, spring-damper, wheel, road."""

from __future__ import annotations

import numpy as np

from mr_suspension_env.envs.batch import QuarterCarBatch
from mr_suspension_env.vehicle.body import Q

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


def draw_body(config, x: np.ndarray, currents: np.ndarray, t: float,
              size: tuple[int, int] = (800, 400)) -> np.ndarray:  # fmt: skip
    """A half or full car as an RGB array: a side view (the body's heave and pitch over the
    left wheels) and, on the full car, a rear view (heave and roll over the rear wheels), the
    motions :data:`EXAGGERATION` times larger than life; each damper's coil current as a bar.
    ``x`` is the car's state (:attr:`~mr_suspension_env.envs.body_batch.BodyCarBatch.x`)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon, Rectangle

    levers = config.levers  # (corners, coordinates): 1, -x_c, (y_c)
    along, across = -levers[:, 1], levers[:, 2] if levers.shape[1] > 2 else np.zeros(len(levers))
    heave, pitch, roll = x[Q.heave], x[Q.pitch], x[Q.roll]  # no roll on the half car: 0
    wheels = x[Q.wheel : Q.wheel + config.corners]
    # on the screen: the side view with the front to the right (the body rises by -pitch per
    # metre forward); the rear view seen from behind, the car's left (y > 0) to the left (the
    # body rises by roll per metre to the left, -roll per metre on the screen)
    views = [("side", along, -pitch)]
    if config.kind == "full":
        views.append(("rear", -across, -roll))
    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    for k, (view, position, slope) in enumerate(views):

        def body_at(p, slope=slope):  # the body's underside [drawing units] at screen p
            return 1.0 + EXAGGERATION * (heave + slope * p)

        ax = fig.add_axes((k / len(views), 0.0, 1 / len(views), 0.85))
        span = 1.4 * max(np.max(np.abs(position)), 0.5)
        ax.set_xlim(-span, span)
        ax.set_ylim(-0.3, 1.6)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.fill_between([-span, span], -0.3, 0.0, color="0.55")
        left, right = -span * 0.9, span * 0.9  # the body's outline over the view
        ax.add_patch(Polygon([(left, body_at(left)), (right, body_at(right)),
                              (right, body_at(right) + 0.3), (left, body_at(left) + 0.3)],
                             color="tab:blue"))  # fmt: skip
        for c in range(config.corners):
            if view == "side" and across[c] < 0 and config.kind == "full":
                continue  # the side view shows the left wheels
            if view == "rear" and along[c] >= 0:
                continue  # the rear view shows the rear wheels
            p = position[c]
            wheel = 0.3 + EXAGGERATION * wheels[c]
            if view == "side":
                ax.add_patch(Circle((p, wheel), 0.28, color="0.15"))
            else:  # a tyre seen from behind
                ax.add_patch(Rectangle((p - 0.11, wheel - 0.28), 0.22, 0.56, color="0.15"))
            ax.plot([p, p], [wheel + 0.12, body_at(p)], color="k", lw=2)
            share = currents[c] / config.damper.current_range[1]
            ax.add_patch(Rectangle((p - 0.06, wheel + 0.3), 0.12, 0.45 * share,
                                   color="tab:red"))  # fmt: skip
            ax.text(p, -0.22, f"{config.corner_names[c]}\n{currents[c]:.2f} A", ha="center",
                    fontsize=7, color="w")  # fmt: skip
        ax.text(-span, 1.5, "side: heave, pitch" if view == "side" else "rear: heave, roll",
                fontsize=9)  # fmt: skip
    fig.text(0.01, 0.94, f"{config.kind} car   t = {t:5.2f} s   (motions x{EXAGGERATION:g})",
             fontsize=10)  # fmt: skip
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def show(frame: np.ndarray, window, fps: float):
    """``render_mode="human"``: ``frame`` in a matplotlib window, held for one control period
    (``1 / fps``); returns the window's image, which the next call updates. On a backend
    without windows (Agg, a machine without a display) matplotlib says so and only waits."""
    import matplotlib.pyplot as plt

    if window is None or not plt.fignum_exists(window.figure.number):
        fig = plt.figure(figsize=(frame.shape[1] / 100, frame.shape[0] / 100))
        ax = fig.add_axes((0, 0, 1, 1))
        ax.axis("off")
        window = ax.imshow(frame)
        plt.show(block=False)
    else:
        window.set_data(frame)
    plt.pause(1.0 / fps)
    return window


def close(window) -> None:
    """Close a window of :func:`show`."""
    if window is not None:
        import matplotlib.pyplot as plt

        plt.close(window.figure)
