"""Large input: ``viz-app estimate`` on generated terminal-area files of 10⁶ and 10⁷ rows.

The files are synthetic, in the project CSV schema with every column: a few hundred aircraft
over an hour (10⁶ rows: 280 aircraft with a report a second, the size of an OpenSky hour
around a large airport), each flying a straight climb or descent through the area, with Mode-S
winds on every row. Each run is a fresh process (``viz-app estimate`` as a user runs it, with
its default 100,000 particles); its wall time and peak resident memory (``ru_maxrss`` of the
child) are printed. The 10⁷-row file takes about 1.1 GB of disk in the temporary folder.

    python -m benchmarks.bench_large_input            # 10⁶ rows
    python -m benchmarks.bench_large_input --rows 1e7 # also 10⁷
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

HEADER = ("timestamp,icao24,latitude,longitude,altitude,callsign,typecode,groundspeed,track,"
          "vertical_rate,tas,heading,nacp,nacv,wind_speed,wind_direction")


def write_traffic(path: Path, rows: int, seed: int = 0, per_hour: float = 1e6) -> None:
    """``rows`` reports at 1 Hz of ``rows / per_hour · 280`` aircraft-hours (module docstring)."""
    rng = np.random.default_rng(seed)
    hours = max(1, round(rows / per_hour))
    per_aircraft = 3600
    n_aircraft = -(-rows // per_aircraft)
    t_start = 1_717_243_200 + rng.integers(0, 3600 * hours - per_aircraft + 1, n_aircraft)
    lat0, lon0 = 52.31, 4.76
    chunk = 50
    with path.open("w") as f:
        f.write(HEADER + "\n")
        written = 0
        for a0 in range(0, n_aircraft, chunk):
            a = np.arange(a0, min(a0 + chunk, n_aircraft))
            k = np.arange(per_aircraft)
            n = min(len(a) * per_aircraft, rows - written)
            if n <= 0:
                break
            ai, ki = np.repeat(a, per_aircraft)[:n], np.tile(k, len(a))[:n]
            trk = rng.uniform(0, 360, n_aircraft)[ai]
            climb = (ai % 2 == 0)
            gs = 250.0 + 0.02 * ki
            vr = np.where(climb, 1500.0, -1000.0)
            alt = np.clip(np.where(climb, 1000.0, 15000.0) + vr / 60.0 * ki, 0, 30000)
            dist_nm = gs / 3600.0 * ki - 30.0
            lat = lat0 + dist_nm / 60.0 * np.cos(np.radians(trk))
            lon = lon0 + dist_nm / 60.0 * np.sin(np.radians(trk)) / np.cos(np.radians(lat0))
            ws = 10.0 + alt / 1000.0 + rng.normal(0, 2, n)
            frame = pd.DataFrame({
                "timestamp": t_start[ai] + ki,
                "icao24": np.char.mod("%06x", 0x400000 + ai),
                "latitude": np.round(lat, 6), "longitude": np.round(lon, 6),
                "altitude": np.round(alt, -1), "callsign": np.char.mod("TST%04d", ai),
                "typecode": np.where(ai % 3 == 0, "A320", "B738"),
                "groundspeed": np.round(gs, 1), "track": np.round(trk, 2),
                "vertical_rate": vr, "tas": np.round(gs - 15.0, 1),
                "heading": np.round((trk + 3.0) % 360.0, 2), "nacp": 10, "nacv": 2,
                "wind_speed": np.round(ws, 2), "wind_direction": np.round(240.0 + 0 * ws, 1),
            })
            frame.to_csv(f, header=False, index=False)
            written += n


def run_estimate(path: Path, particles: int) -> tuple[float, float, int]:
    """Wall seconds, peak resident MB and exit status of one ``viz-app estimate``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "viz_app.cli", "estimate", "--flight",
                           str(path), "--particles", str(particles)],
                          capture_output=True, text=True,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    wall = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if proc.returncode:
        print(proc.stderr.strip().splitlines()[-1] if proc.stderr else "failed", flush=True)
    else:
        print("  " + proc.stdout.strip().splitlines()[0], flush=True)
    # ru_maxrss of children is the largest of any child so far: report it only when it grew
    return wall, max(peak, before) / 1024.0 if peak > before else float("nan"), proc.returncode


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=float, action="append", help="default: 1e6")
    p.add_argument("--keep", type=Path, metavar="DIR",
                   help="write the files here and reuse them on the next run")
    p.add_argument("--particles", type=int, default=100_000,
                   help="particles of the mass filter (default: viz-app estimate's)")
    args = p.parse_args()
    sizes = [int(r) for r in (args.rows or [1e6])]
    if 1_000_000 not in sizes:
        sizes.insert(0, 1_000_000)
    with tempfile.TemporaryDirectory() as tmp:
        for rows in sorted(sizes):
            path = (args.keep or Path(tmp)) / f"traffic_{rows}.csv"
            if not path.exists():
                t = time.perf_counter()
                write_traffic(path, rows)
                print(f"{rows:,} rows: generated {path.stat().st_size / 1e6:.0f} MB in "
                      f"{time.perf_counter() - t:.0f} s", flush=True)
            wall, peak_mb, rc = run_estimate(path, args.particles)
            print(f"{rows:,} rows: viz-app estimate --particles {args.particles}: {wall:.1f} s, "
                  f"peak {peak_mb:,.0f} MB, exit {rc}", flush=True)
            if args.keep is None:
                path.unlink()


if __name__ == "__main__":
    main()
