"""The README and the documentation pages: their results tables are those the results files
give (docs/tables.py), and the README stays a short user guide."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_generated_tables_match_the_results_files() -> None:
    run = subprocess.run(
        [sys.executable, "-B", str(ROOT / "docs" / "tables.py"), "--check"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert run.returncode == 0, run.stderr + run.stdout


def test_the_readme_is_at_most_15_kb() -> None:
    size = (ROOT / "README.md").stat().st_size
    assert size <= 15_000, f"README.md is {size} bytes; the limit is 15,000 (move text to docs/)"
