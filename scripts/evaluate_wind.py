"""Hold-out evaluation of the wind filter on the Schiphol hour (the table of docs/models/wind.md).

    python -m scripts.evaluate_wind [--seeds 3-12] [--q Q --r-alt R --alpha A ...]
"""

from __future__ import annotations

import argparse

import numpy as np
from threadpoolctl import threadpool_limits

from core import load_flight
from core.wind import METHODS, WindSettings, holdout

SCHIPHOL = "sample_flights/schiphol_20170111_1200-1300UTC.csv.gz"


def main() -> None:
    d = WindSettings()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--flight", default=SCHIPHOL)
    p.add_argument("--seeds", default="3-12", help="random 80/20 splits, e.g. 3-12")
    p.add_argument("--q", type=float, default=d.q)
    p.add_argument("--r-alt", type=float, default=d.r_alt)
    p.add_argument("--alpha", type=float, default=d.alpha)
    p.add_argument("--max-distance-nm", type=float, default=d.max_distance_nm)
    p.add_argument("--variant", default=d.variant)
    a = p.parse_args()
    lo, _, hi = a.seeds.partition("-")
    seeds = range(int(lo), int(hi or lo) + 1)
    settings = WindSettings(q=a.q, r_alt=a.r_alt, alpha=a.alpha,
                            max_distance_nm=a.max_distance_nm, variant=a.variant)
    flight = load_flight(a.flight)
    with threadpool_limits(1):
        results = [holdout(flight, settings, seed=s) for s in seeds]
    print(f"{flight.path.name}: {len(results)} splits (seeds {a.seeds}), "
          f"{sum(r.n_reports for r in results)} held-out reports in all; mean RMS per split")
    print(f"{'method':<18}{'speed m/s':>10}{'dir deg':>10}{'vector m/s':>12}")
    for m in METHODS:
        row = [np.mean([r.rms[m][k] for r in results]) for k in ("speed", "direction", "vector")]
        print(f"{m:<18}{row[0]:>10.2f}{row[1]:>10.1f}{row[2]:>12.2f}")


if __name__ == "__main__":
    main()
