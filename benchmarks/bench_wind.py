"""Wind filters: this project's run vs filterpy's KalmanFilter looping over the same data.

Both sides get the same observations, C rows, R and Q; filterpy predicts every second (F = I)
and updates with H = C in the seconds that have data. Best of several repeats, ratios in the
same process. BLAS is limited to one thread (small matrices: threads only cost here).

    python -m benchmarks.bench_wind
"""

from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter
from threadpoolctl import threadpool_info, threadpool_limits

from benchmarks.report import record
from benchmarks.timing import best_time_s
from core.flight import load_flight
from core.wind.estimate import DIRECTION_SCALE, WindSettings, initial_state
from core.wind.kalman import JointRun, WindFilterRun
from core.wind.observations import wind_observations
from core.wind.own_track import ground_station

SCHIPHOL = "sample_flights/schiphol_20170111_1200-1300UTC.csv.gz"


def filterpy_loop(run: WindFilterRun) -> None:
    n, p = run.bins.n, run.params
    kf = KalmanFilter(dim_x=n, dim_z=1)
    kf.x, kf.P = run.x0.reshape(n, 1).copy(), np.eye(n) * p.p0
    kf.F, kf.Q = np.eye(n), np.eye(n) * p.q
    steps = {int(k): s for s, k in enumerate(run.k_steps)}
    for k in range(run.n_steps):
        kf.predict()
        s = steps.get(k)
        if s is not None:
            lo, hi = run.joint.bounds[s], run.joint.bounds[s + 1]
            kf.update(run.y[lo:hi].reshape(-1, 1), R=np.diag(run.r[lo:hi]),
                      H=run.joint.c_rows(lo, hi))


def synthetic(hours: float, rate_per_s: float, rng: np.random.Generator):
    """A terminal area's reports: Poisson arrivals, altitudes 0-10,000 ft, a drifting profile."""
    n = rng.poisson(rate_per_s * hours * 3600)
    t = np.sort(rng.uniform(0, hours * 3600, n))
    alt = rng.uniform(0, 10000, n)
    speed = 5 + 15 * (alt / 10000) ** (1 / 7) + 2 * np.sin(t / 5000) + rng.normal(0, 2.5, n)
    direction = (250 + 20 * alt / 10000 + rng.normal(0, 10, n)) % 360
    d = rng.uniform(0, 20, n)
    return t, alt, speed, direction, d


def compare(label: str, t, alt, speed, direction, d, x0s: dict, settings: WindSettings,
            repeats: int) -> None:
    bins = settings.bins
    sp, dp = settings.speed_params, settings.direction_params
    Y = np.column_stack([speed, direction])
    X0 = np.column_stack([x0s["speed"], x0s["direction"]])

    def ours_both() -> None:  # what estimate_wind runs: one pass, shared gain
        JointRun(bins, sp, t, alt, Y, d, X0, channels=((1.0, False), (DIRECTION_SCALE, True)))

    both = best_time_s(ours_both, repeats)
    single = {name: best_time_s(
        lambda p=p, y=y, n=name: WindFilterRun(bins, p, t, alt, y, d, x0s[n]), repeats)
        for name, p, y in (("speed", sp, speed), ("direction", dp, direction))}
    ref = {}
    for name, p, y in (("speed", sp, speed), ("direction", dp, direction)):
        run = WindFilterRun(bins, p, t, alt, y, d, x0s[name])
        ref[name] = best_time_s(lambda r=run: filterpy_loop(r), max(1, repeats // 3))
    ref_both = sum(ref.values())
    print(f"\n{label}: {len(t)} observations over {int(t[-1] - t[0]) + 1} s, {bins.n} bins")
    print(f"  both filters, one shared-gain pass: {both * 1e3:7.1f} ms   filterpy loops, both: "
          f"{ref_both * 1e3:7.1f} ms   speed-up {ref_both / both:5.1f}x "
          f"(per filter {both / 2 * 1e3:.1f} ms vs {ref_both / 2 * 1e3:.1f} ms)")
    for name in ("speed", "direction"):
        print(f"  {name:<9} alone: ours {single[name] * 1e3:7.1f} ms   filterpy loop "
              f"{ref[name] * 1e3:7.1f} ms   speed-up {ref[name] / single[name]:5.1f}x")
    record("wind", f"{label}: both filters", both * 1e3, "ms",
           baseline="filterpy loops", ratio=ref_both / both)


def main() -> None:
    with threadpool_limits(1):
        blas = [f"{i['internal_api']} {i['num_threads']} thread(s)" for i in threadpool_info()]
        print("BLAS:", ", ".join(blas))
        settings = WindSettings()
        flight = load_flight(SCHIPHOL)
        obs = wind_observations(flight)
        own = ground_station(flight)
        d = own.distance_nm(obs.east_m, obs.north_m)
        keep = settings.bins.contains(obs.alt_ft) & (d <= settings.max_distance_nm)
        obs, d = obs.subset(keep), d[keep]
        compare("Schiphol hour 2017-01-11 12-13 UTC", obs.t, obs.alt_ft, obs.speed_ms,
                obs.direction_deg, d, initial_state(settings, obs), settings, repeats=7)
        rng = np.random.default_rng(0)
        t, alt, s, dirn, dd = synthetic(10.0, 3.0, rng)
        x0 = {"speed": np.full(settings.bins.n, 10.0), "direction": np.full(settings.bins.n, 250.0)}
        compare("synthetic ten hours, 3 reports/s", t, alt, s, dirn, dd, x0, settings, repeats=3)


if __name__ == "__main__":
    main()
