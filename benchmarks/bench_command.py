"""The whole ``viz-app estimate`` command, start-up included, against filterpy's loops over the
same wind filters: 10 hours of terminal-area traffic, 240 aircraft (``benchmarks.traffic``).

Printed: the command's wall time in a fresh process (its mass filter on 1,000 particles), once
with an empty performance cache (``core.mass.performance_cache``: openap imported, the thrust
tables built and stored) and then with it filled (best of a few); its start-up alone
(``viz-app estimate --help``: the imports the command loads before any work); the wind
filters' own run in this process (``estimate_wind``, compiled pass loaded); and the time of
filterpy's ``KalmanFilter`` looping over both wind filters of the same reports in this
process (best of a few). The ratios say how many times faster the whole command, and the
filters alone, are than the loops.

    python -m benchmarks.bench_command
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

from benchmarks.bench_wind import filterpy_loop
from benchmarks.machine import Steal, describe
from benchmarks.report import record
from benchmarks.timing import best_time_s
from benchmarks.traffic import write_traffic
from core.flight import load_flight
from core.wind.estimate import WindSettings, estimate_wind
from core.wind.observations import wind_observations


def command_s(argv: list[str], cache: Path, repeats: int = 3) -> float:
    """Best wall time of ``viz-app ARGV`` in a fresh process, with the performance cache
    ``cache``."""
    env = {**os.environ, "VIZ_APP_CACHE_DIR": str(cache)}

    def once() -> None:
        subprocess.run([sys.executable, "-m", "viz_app.cli", *argv], check=True, env=env,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return best_time_s(once, repeats)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = write_traffic(Path(tmp) / "ten_hours.csv", hours=10, per_hour=24)
        flight = load_flight(path)
        obs = wind_observations(flight)
        wind = estimate_wind(flight, WindSettings(), observations=obs)
        with threadpool_limits(1):
            loops = sum(best_time_s(lambda r=run: filterpy_loop(r), 2)
                        for run in wind.runs.values())
            filters = best_time_s(
                lambda: estimate_wind(flight, WindSettings(), observations=obs), 5)
        cache = Path(tmp) / "cache"
        t = time.perf_counter()
        with Steal() as stolen:
            start = command_s(["estimate", "--help"], cache)
            argv = ["estimate", "--flight", str(path), "--particles", "1000"]
            cold = command_s(argv, cache, repeats=1)
            whole = command_s(argv, cache)
        print(describe())
        print(f"ten hours, {len(flight.aircraft)} aircraft, {len(flight.frame):,} reports, "
              f"{len(wind.observations):,} wind observations used "
              f"(measured in {time.perf_counter() - t:.0f} s)")
        print(f"  viz-app estimate, whole command: {whole:6.2f} s   of which start-up "
              f"{start:5.2f} s   (first run, performance cache empty: {cold:5.2f} s, ratio "
              f"{loops / cold:4.1f}x)")
        print(f"  filterpy loops, both wind filters: {loops:6.2f} s   ratio {loops / whole:4.1f}x")
        print(f"  the wind filters alone (estimate_wind): {filters:6.3f} s   ratio "
              f"{loops / filters:5.1f}x")
        print(f"  while the commands ran: {stolen}")
        record("command", "viz-app estimate, ten hours of 240 aircraft", whole, "s",
               baseline="filterpy loops", ratio=loops / whole)
        record("command", "estimate_wind, ten hours of 240 aircraft", filters, "s",
               baseline="filterpy loops", ratio=loops / filters)


if __name__ == "__main__":
    main()
