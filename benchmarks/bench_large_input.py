"""Large input: ``viz-app estimate`` on generated terminal-area files of several shapes.

The files are synthetic, in the project CSV schema (:data:`SHAPES`): full state vectors (~280
aircraft an hour with every column, the size of an OpenSky hour around a large airport), wind
reports only (400 aircraft per 10⁶ rows, seven columns), many short tracks (4,000 aircraft of
250 s) and few long ones (20 aircraft of 14 h). Each aircraft climbs or descends through the
terminal area with a report a second and a Mode-S wind on every row. Each run is a fresh
process (``viz-app estimate`` as a user runs it, with its default particles); its wall time and
peak resident memory (``ru_maxrss`` of that child, from ``wait4``) are printed beside the
budget of ``core.limits.memory_budget_bytes`` (1.5 GB per 10⁶ rows, linear above).

    python -m benchmarks.bench_large_input                      # 10⁵ and 10⁶ rows
    python -m benchmarks.bench_large_input --rows 1e7 --shape "full state vectors"
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

HEADER = ("timestamp,icao24,latitude,longitude,altitude,callsign,typecode,groundspeed,track,"
          "vertical_rate,tas,heading,nacp,nacv,wind_speed,wind_direction")


# the shapes of terminal-area data: (seconds per aircraft, columns written)
WIND_ONLY = ("timestamp", "icao24", "latitude", "longitude", "altitude", "wind_speed",
             "wind_direction")
SHAPES: dict[str, tuple[int, tuple[str, ...] | None]] = {
    "full state vectors": (3600, None),   # ~280 aircraft an hour, every column
    "wind reports only": (2500, WIND_ONLY),  # 400 aircraft per 10⁶ rows, Mode-S winds
    "many short tracks": (250, None),     # 4,000 aircraft per 10⁶ rows
    "few long tracks": (50_000, None),    # 20 aircraft per 10⁶ rows, 14 h each
}


def write_traffic(path: Path, rows: int, seed: int = 0, per_aircraft: int = 3600,
                  columns: tuple[str, ...] | None = None) -> None:
    """``rows`` reports at 1 Hz, ``per_aircraft`` seconds an aircraft, starting at random
    within ``rows / 10⁶`` hours (at least one); ``columns`` of :data:`HEADER` (all if None)."""
    rng = np.random.default_rng(seed)
    hours = max(1, round(rows / 1e6))
    n_aircraft = -(-rows // per_aircraft)
    t_start = 1_717_243_200 + rng.integers(0, 3600 * hours, n_aircraft)
    lat0, lon0 = 52.31, 4.76
    chunk = max(1, 200_000 // per_aircraft)
    names = columns or tuple(HEADER.split(","))
    with path.open("w") as f:
        f.write(",".join(names) + "\n")
        written = 0
        for a0 in range(0, n_aircraft, chunk):
            a = np.arange(a0, min(a0 + chunk, n_aircraft))
            n = min(len(a) * per_aircraft, rows - written)
            if n <= 0:
                break
            ai = np.repeat(a, per_aircraft)[:n]
            ki = np.tile(np.arange(per_aircraft), len(a))[:n]
            trk = rng.uniform(0, 360, n_aircraft)[ai]
            climb = (ai % 2 == 0)
            gs = 250.0 + 0.02 * np.minimum(ki, 3600)
            vr = np.where(climb, 1500.0, -1000.0) * (ki < 1200)
            alt = np.clip(np.where(climb, 1000.0, 15000.0)
                          + np.where(climb, 1500.0, -1000.0) / 60.0 * np.minimum(ki, 1200),
                          0, 9500)
            # back and forth within 18 NM of the airport: every report a usable wind
            dist_nm = np.abs((gs / 3600.0 * ki + 18.0) % 72.0 - 36.0) - 18.0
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
            frame[list(names)].to_csv(f, header=False, index=False)
            written += n


def run_estimate(path: Path, particles: int | None, extra: list[str] | None = None
                 ) -> tuple[float, float, int, str]:
    """Wall seconds, peak resident MB, exit status and first output line of one
    ``viz-app estimate`` in a fresh process (its largest process: it or a child)."""
    cmd = [sys.executable, "-m", "viz_app.cli", "estimate", "--flight", str(path),
           *(extra or [])]
    if particles is not None:
        cmd += ["--particles", str(particles)]
    t = time.perf_counter()
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cmd, stdout=out, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t
        out.seek(0)
        err.seek(0)
        text = (err.read().strip().splitlines() or ["failed"])[-1] if proc.returncode else \
            (out.read().strip().splitlines() or [""])[0]
    return wall, usage.ru_maxrss / 1024.0, proc.returncode, text


def main() -> None:
    from core.limits import memory_budget_bytes

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=float, action="append", help="default: 1e5 and 1e6")
    p.add_argument("--shape", action="append", choices=list(SHAPES),
                   help="default: every shape")
    p.add_argument("--keep", type=Path, metavar="DIR",
                   help="write the files here and reuse them on the next run")
    p.add_argument("--particles", type=int, help="particles (default: viz-app estimate's)")
    args = p.parse_args()
    sizes = sorted(int(r) for r in (args.rows or [1e5, 1e6]))
    shapes = args.shape or list(SHAPES)
    print(f"{'shape':20s} {'rows':>11s} {'aircraft':>8s} {'wall s':>7s} {'peak MB':>8s} "
          f"{'budget MB':>9s}  exit", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for rows in sizes:
            for shape in shapes:
                per_aircraft, columns = SHAPES[shape]
                name = f"{shape.replace(' ', '_')}_{rows}.csv"
                path = (args.keep or Path(tmp)) / name
                if not path.exists():
                    write_traffic(path, rows, per_aircraft=per_aircraft, columns=columns)
                wall, peak_mb, rc, line = run_estimate(path, args.particles)
                budget = memory_budget_bytes(rows) / 1e6
                n_aircraft = -(-rows // per_aircraft)
                print(f"{shape:20s} {rows:>11,} {n_aircraft:>8,} {wall:7.1f} {peak_mb:8.0f} "
                      f"{budget:9.0f}  {rc}{'' if rc == 0 else ': ' + line}", flush=True)
                if args.keep is None:
                    path.unlink()


if __name__ == "__main__":
    main()
