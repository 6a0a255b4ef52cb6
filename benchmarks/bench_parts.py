"""A file in parts on Dask: ``viz-app estimate --flight FOLDER`` against the same rows as one
file, each a fresh process (as a user runs it), on N local workers.

The rows are :func:`benchmarks.bench_large_input.write_traffic`'s full state vectors, cut
into parts by row (each part holds pieces of many aircraft, so the shuffle by icao24 has work
to do). A few particles: this measures the reading route; the particle filter costs the same
on both (``benchmarks/bench_large_input.py`` runs it with its default particles). Printed:
wall time, its ratio to the one-file run of the same process tree, and the peak resident
memory of the largest process (``ru_maxrss`` from ``wait4``: the driver or a worker).

    python -m benchmarks.bench_parts                 # 10⁶ rows in 8 parts, 1 and 2 workers
    python -m benchmarks.bench_parts --rows 2e6 --parts 16 --workers 4
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from benchmarks.bench_large_input import run_estimate, write_traffic


def split(joined: Path, folder: Path, parts: int) -> None:
    """``joined``'s rows in ``parts`` CSV parts of consecutive rows."""
    folder.mkdir()
    rows = sum(1 for _ in joined.open()) - 1
    per = -(-rows // parts)
    for i, chunk in enumerate(pd.read_csv(joined, chunksize=per, dtype=str)):
        chunk.to_csv(folder / f"part-{i:03d}.csv", index=False)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=float, default=1e6)
    p.add_argument("--parts", type=int, default=8)
    p.add_argument("--workers", type=int, action="append", help="default: 1 and 2")
    p.add_argument("--particles", type=int, default=1000)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        joined = Path(tmp) / "joined.csv"
        write_traffic(joined, int(args.rows))
        split(joined, Path(tmp) / "parts", args.parts)
        print(f"{int(args.rows):,} rows (full state vectors), {args.parts} parts, "
              f"{args.particles} particles")
        print(f"{'run':<28} {'wall s':>8} {'ratio':>6} {'peak MB':>8}  first line")
        base, mb, _, text = run_estimate(joined, args.particles)
        print(f"{'one file':<28} {base:8.1f} {1.0:6.2f} {mb:8.0f}  {text[:60]}")
        for n in args.workers or [1, 2]:
            wall, mb, _, text = run_estimate(Path(tmp) / "parts", args.particles,
                                              ["--workers", str(n)])
            label = f"{args.parts} parts, {n} worker{'s' if n > 1 else ''}"
            print(f"{label:<28} {wall:8.1f} {wall / base:6.2f} {mb:8.0f}  {text[:60]}")


if __name__ == "__main__":
    main()
