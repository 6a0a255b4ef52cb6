"""The whole-climb posterior (``core.mass.climb_posterior``) on the fuel-flow A320's 16 pieces.

Its EKF grid (about 2,400 (m, η) nodes a piece, one per second) with the covariance's time
update and measurement update compiled (``core.mass.ekf_compiled``), against the same run with
numpy's batched products (the reference path), taking turns in one process after a warm-up
(imports, compiled code loaded). Prints both times, their ratio and the two answers.

    .venv/bin/python -m benchmarks.bench_climb_posterior
"""

from __future__ import annotations

import os
import time

import core.mass.ekf_compiled as ekf_compiled
from benchmarks.report import record
from core import load_flight
from core.mass.climb_posterior import climb_posterior
from core.threads import limit_blas_threads

FLIGHT = "sample_flights/climb_fuelflow_a320.csv"
ROUNDS = 2


def timed(flight: object, compiled: bool) -> tuple[float, float, float]:
    """(seconds, mass, σ) of one whole-climb posterior, compiled EKF or numpy's."""
    before = ekf_compiled.AVAILABLE
    ekf_compiled.AVAILABLE = compiled and before
    try:
        t = time.perf_counter()
        post = climb_posterior(flight, aircraft="a320")  # type: ignore[arg-type]
        return time.perf_counter() - t, post.mass_kg, post.mass_std_kg
    finally:
        ekf_compiled.AVAILABLE = before


def main() -> None:
    limit_blas_threads()  # as the viz-app command
    flight = load_flight(FLIGHT)
    climb_posterior(flight, aircraft="a320", max_pieces=1)  # warm-up
    print(f"whole-climb posterior, {FLIGHT} as A320, 16 pieces; load average "
          f"{os.getloadavg()[0]:.1f} ({os.cpu_count()} cores)")
    fast, slow = [], []
    for _ in range(ROUNDS):
        fast.append(timed(flight, True))
        slow.append(timed(flight, False))
    tf, ts = min(r[0] for r in fast), min(r[0] for r in slow)
    print(f"  compiled EKF   {tf:6.2f} s   mass {fast[0][1]:,.1f} ± {fast[0][2]:,.1f} kg")
    print(f"  numpy EKF      {ts:6.2f} s   mass {slow[0][1]:,.1f} ± {slow[0][2]:,.1f} kg")
    print(f"  speed-up {ts / tf:.2f}x; masses differ by {abs(fast[0][1] / slow[0][1] - 1):.1e}")
    record("climb_posterior", "whole-climb posterior, fuel-flow A320 (best of 2)", tf, "s",
           baseline="numpy EKF", ratio=ts / tf)


if __name__ == "__main__":
    main()
