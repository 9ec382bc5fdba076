"""Write the sample damper test data that ships with the package, so that ``mr-suspension
fit-anfis sample`` runs as documented without data of one's own.

    python experiments/make_sample_data.py

The paper's test protocol on the published network, reduced: 25 mm sinusoids at 0.50, 0.75,
1.00, 1.25 and 1.50 Hz, 0-0.8 A in 0.1 A steps, the 10th cycle of each at 100 samples a
cycle (4,500 rows), with the velocity recorded beside the displacement (a sample too short for
differentiating the displacement). The noise of ``experiments/train_anfis_paper.py`` (10 N on
the force, 0.02 mm on the displacement and 0.2 mm/s on the velocity) from seed 2017. Writes
``mr_suspension_env/dampers/data/sample_tests.csv``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from mr_suspension_env.dampers import AnfisDamper, sinusoid
from mr_suspension_env.dampers.anfis_data import SAMPLE_DATA

FREQUENCIES = (0.50, 0.75, 1.00, 1.25, 1.50)
CURRENTS = np.round(np.arange(0.0, 0.81, 0.1), 1)
AMPLITUDE_MM, SAMPLES_PER_CYCLE = 25.0, 100
NOISE = {"force_kn": 0.010, "displacement_mm": 0.02, "velocity_mm_s": 0.2}


def write(path: Path, seed: int = 2017) -> int:
    published, rng, rows = AnfisDamper.from_paper(), np.random.default_rng(seed), 0
    with path.open("w", newline="") as handle:
        out = csv.writer(handle)
        out.writerow(["test", "time", "displacement_mm", "velocity_mm_s", "current_a",
                      "force_kn"])  # fmt: skip
        for f in FREQUENCIES:
            for i in CURRENTS:
                t, d, v = sinusoid(AMPLITUDE_MM / 1e3, f, samples_per_cycle=SAMPLES_PER_CYCLE)
                t = t + 9 / f  # the 10th cycle
                force = 1e-3 * published.force(d, v, i)
                noisy = {
                    "displacement_mm": 1e3 * d + rng.normal(0, NOISE["displacement_mm"], d.size),
                    "velocity_mm_s": 1e3 * v + rng.normal(0, NOISE["velocity_mm_s"], d.size),
                    "force_kn": force + rng.normal(0, NOISE["force_kn"], d.size),
                }
                for k in range(t.size):
                    out.writerow([f"{f:.2f}Hz-{i:.1f}A", f"{t[k]:.6f}",
                                  f"{noisy['displacement_mm'][k]:.4f}",
                                  f"{noisy['velocity_mm_s'][k]:.3f}", f"{i:.1f}",
                                  f"{noisy['force_kn'][k]:.5f}"])  # fmt: skip
                    rows += 1
    return rows


if __name__ == "__main__":
    path = Path(str(SAMPLE_DATA))
    print(f"wrote {write(path)} rows to {path}")
