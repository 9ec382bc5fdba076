"""Benchmark ANFIS training (epochs per second) and evaluation (fitted vs published network).

    python -m speed.anfis [--repeats 5] [--json speed/results/anfis.json]

Training: the paper-sized problem (5-6-3 MFs, 90 rules, 9000 samples: 45 loops of 200
samples), hybrid rule, 10 epochs per repetition. Evaluation: the damper force (domain
strategy included) at 100,000 random points through the numpy interface (which runs the
compiled form, compiled before the timing), published network against a network of the same
size fitted here. Prints the median and the spread (min-max) of the repetitions.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from mr_suspension_env.dampers import AnfisDamper, sinusoid


def paper_sized_data() -> tuple[np.ndarray, np.ndarray]:
    published = AnfisDamper.from_paper()
    xs, ys = [], []
    for f in (0.5, 0.75, 1.0, 1.25, 1.5):
        for i in np.round(np.arange(0, 0.81, 0.1), 1):
            _, d, v = sinusoid(0.025, f, samples_per_cycle=200)
            xs.append(np.stack([1e3 * d, 1e3 * v, np.full(d.size, i)], 1))
            ys.append(1e-3 * published.force(d, v, i))
    return np.concatenate(xs), np.concatenate(ys)


def timed(function, repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--json", type=Path, default=Path(__file__).parent / "results" / "anfis.json"
    )
    args = parser.parse_args()
    import torch

    from mr_suspension_env.dampers.anfis_training import train_anfis

    x, y = paper_sized_data()
    epochs = 10
    train_times = timed(lambda: train_anfis(x, y, epochs=epochs), args.repeats)
    epochs_per_s = [epochs / t for t in train_times]
    fitted_network = train_anfis(x, y, epochs=epochs).network
    published = AnfisDamper.from_paper()
    fitted = AnfisDamper(fitted_network)
    rng = np.random.default_rng(0)
    n = 100_000
    d, v, i = rng.uniform(-0.04, 0.04, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0, 0.8, n)
    published.force(d[:1], v[:1], i[:1])  # compiles the numpy interface's loop
    published_s = timed(lambda: published.force(d, v, i), args.repeats)
    fitted_s = timed(lambda: fitted.force(d, v, i), args.repeats)
    rows = {
        "training epochs/s (5-6-3, 9000 samples, hybrid)": epochs_per_s,
        "published damper force, points/s": [n / t for t in published_s],
        "fitted damper force, points/s": [n / t for t in fitted_s],
    }
    report = {
        "machine": platform.processor() or platform.machine(),
        "torch_threads": torch.get_num_threads(),
        "python": platform.python_version(),
        "torch": torch.__version__,
        "results": {
            k: {"median": statistics.median(v), "min": min(v), "max": max(v)}
            for k, v in rows.items()
        },
    }
    ratio = statistics.median(rows["fitted damper force, points/s"]) / statistics.median(
        rows["published damper force, points/s"]
    )
    report["results"]["fitted / published evaluation speed"] = {"median": ratio}
    print(f"{'measure':52s} {'median':>12s} {'min':>12s} {'max':>12s}")
    for name, values in rows.items():
        print(
            f"{name:52s} {statistics.median(values):12.4g} {min(values):12.4g} {max(values):12.4g}"
        )
    print(f"{'fitted / published evaluation speed':52s} {ratio:12.3f}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=1) + "\n")


if __name__ == "__main__":
    main()
