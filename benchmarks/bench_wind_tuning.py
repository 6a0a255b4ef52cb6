"""``--tune-wind`` on the Schiphol hour: wall and CPU time, against one filter run (same process).

The target is 30 s on the 2-core machine. The machine is shared, so the load average is printed
with the figures, and the cost is also given as a ratio: tuning time / the time of one
``estimate_wind`` run (both filters, states kept) measured just before and after. BLAS is limited
to one thread (small matrices).

    python -m benchmarks.bench_wind_tuning [--variant components] [--bias-var 4]
"""

from __future__ import annotations

import argparse
import os
import time

from threadpoolctl import threadpool_limits

from core.flight import load_flight
from core.wind.estimate import WindSettings, estimate_wind
from core.wind.observations import wind_observations
from core.wind.own_track import ground_station
from core.wind.tuning import TuneData, tune_wind

SCHIPHOL = "sample_flights/schiphol_20170111_1200-1300UTC.csv.gz"


def _timed(fn):  # -> (result, wall s, cpu s)
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--variant", default="speed_direction")
    p.add_argument("--bias-var", type=float, default=0.0)
    a = p.parse_args()
    with threadpool_limits(1):
        flight = load_flight(SCHIPHOL)
        settings = WindSettings(variant=a.variant, bias_var=a.bias_var)
        own = ground_station(flight)
        obs = wind_observations(flight)
        d = own.distance_nm(obs.east_m, obs.north_m)

        def one_run():
            return estimate_wind(flight, settings, own, observations=obs, d_nm=d)

        base = min(_timed(one_run)[1] for _ in range(5))
        load0 = os.getloadavg()[0]

        def tune():  # what --tune-wind does after loading the file
            data = TuneData.from_flight(flight, settings, own)
            result = tune_wind(data, settings)
            return result, estimate_wind(flight, result.settings, own)

        (result, _), wall, cpu = _timed(tune)
        base = min(base, *(_timed(one_run)[1] for _ in range(5)))
        load1 = os.getloadavg()[0]
    print(f"Schiphol hour, variant {a.variant}, bias_var {a.bias_var:g}; "
          f"load average {load0:.1f} before, {load1:.1f} after ({os.cpu_count()} cores)")
    print("\n".join(result.lines()))
    print(f"  --tune-wind: {wall:.1f} s wall, {cpu:.1f} s CPU (target 30 s); one estimate run "
          f"{base * 1e3:.0f} ms; tuning = {wall / base:.0f} estimate runs "
          f"({result.n_evaluations} likelihood runs)")


if __name__ == "__main__":
    main()
