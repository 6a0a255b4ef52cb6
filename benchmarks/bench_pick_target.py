"""pick_target on a 240-aircraft, 10-hour terminal-area file: one pass against aircraft by aircraft.

The reference is the segment rule applied to one ``per_second`` table per aircraft (what
``climb_segment`` does for its one aircraft, and what ``pick_target`` did for all), run in the
same process on the same flight; the lengths must agree. Best of 3 each.

    .venv/bin/python -m benchmarks.bench_pick_target
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from benchmarks.timing import best_of
from benchmarks.traffic import write_traffic
from core.flight import load_flight
from core.mass.segment import MIN_LENGTH_S, longest_run, per_second, usable_seconds
from core.mass.target import climb_lengths


def lengths_one_by_one(flight) -> dict[str, int]:
    out = {}
    for icao in flight.aircraft:
        start, stop = longest_run(usable_seconds(per_second(flight, icao)[0]))
        out[icao] = stop - start if stop - start >= MIN_LENGTH_S else 0
    return out


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for label, kw in (("10 h, 24 aircraft an hour", {"hours": 10}),
                          ("the same, rough (gaps, no vertical rate, ...)",
                           {"hours": 10, "rough": True})):
            flight = load_flight(write_traffic(Path(tmp) / "traffic.csv", **kw))
            t_ref, ref = best_of(lambda f=flight: lengths_one_by_one(f))
            t_new, new = best_of(lambda f=flight: climb_lengths(f))
            print(f"{label}: {len(flight.frame)} reports of {len(flight.aircraft)} aircraft, "
                  f"{sum(v > 0 for v in ref.values())} with a usable climb")
            print(f"  aircraft by aircraft {1e3 * t_ref:8.1f} ms   one pass {1e3 * t_new:6.1f} ms"
                  f"   speed-up {t_ref / t_new:5.1f}x   equal: {ref == new}")


if __name__ == "__main__":
    main()
