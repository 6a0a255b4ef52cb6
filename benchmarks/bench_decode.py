"""Decoding raw Mode-S frames into the project's table: the BAW3AK climb (71,939 frames).

The baseline is reading the same gzip JSON lines with pandas alone, in the same process: the
ratio says how many times the raw read the whole decode costs (pyModeS per frame, CPR pairs,
Comm-B inference, one row per second). Best of 3 each.

    .venv/bin/python -m benchmarks.bench_decode
"""

from __future__ import annotations

import gzip
from pathlib import Path

import pandas as pd

from benchmarks.report import record
from benchmarks.timing import best_time_s
from core.flight import load_flight

BAW3AK = (Path(__file__).resolve().parents[2] / "shared" / "data"
          / "traffic_docs_tutorial_BAW3AK_400f99_LFBO.jsonl.gz")


def read_raw() -> int:
    with gzip.open(BAW3AK, "rt") as f:
        return len(pd.read_json(f, lines=True, dtype=False))


def main() -> None:
    if not BAW3AK.exists():
        print(f"decode: {BAW3AK} not present, nothing measured")
        return
    frames = read_raw()
    t_raw = best_time_s(read_raw, 3)
    t_dec = best_time_s(lambda: load_flight(BAW3AK), 3)
    print(f"BAW3AK: {frames:,} frames; pandas read {t_raw:.2f} s, decode to the table "
          f"{t_dec:.2f} s ({t_dec / t_raw:.1f}× the raw read, {frames / t_dec:,.0f} frames/s)")
    record("decode", "BAW3AK frames to table", t_dec, "s", baseline="pandas read of the "
           "same file", ratio=t_raw / t_dec)


if __name__ == "__main__":
    main()
