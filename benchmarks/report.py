"""One row per measured figure, for ``benchmarks/run_all.py`` to gather into one table.

A benchmark calls :func:`record` for each figure it prints. Run alone, it only prints as
before; under ``run_all.py`` (``BENCH_RESULTS`` names a file) each row is also appended to that
file as one JSON line. ``baseline`` names what the figure is compared with in the same process
and ``ratio`` is baseline time / our time (> 1: ours faster), or None.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

RESULTS_ENV = "BENCH_RESULTS"


def record(benchmark: str, measure: str, value: float, unit: str, *,
           baseline: str | None = None, ratio: float | None = None) -> None:
    """Add one measured figure to the run's table (no-op outside ``run_all.py``)."""
    path = os.environ.get(RESULTS_ENV)
    if not path:
        return
    row = {"benchmark": benchmark, "measure": measure, "value": float(value), "unit": unit,
           "baseline": baseline, "ratio": None if ratio is None else float(ratio)}
    with Path(path).open("a", encoding="utf-8") as f:
        f.write(json.dumps(row) + "\n")
