"""A class following its instructor: one lead tab and N follower tabs (websocket clients, no
browser) in classroom mode on the same file.

Measures, for a change of α and for a seek made in the lead tab, the time until every
follower has taken it, and how many wind-filter runs the change cost (the shared run cache
should make it one for the whole class). The baseline, in the same process: the same α change
made in one tab of its own (its rerun and redraw). Prints the machine's load average: on a
shared 2-core machine the figures move with it.

    python -m benchmarks.bench_classroom [--clients 30] [--flight F]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCHIPHOL = ROOT / "sample_flights" / "schiphol_20170111_1200-1300UTC.csv.gz"


def main() -> None:
    from tests.viz_app.conftest import args_for, join, wait_for
    from viz_app.server.serve import build_app

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=30)
    ap.add_argument("--flight", type=Path, default=SCHIPHOL)
    ap.add_argument("--target", default="4851b3")
    ap.add_argument("--aircraft", default="A320")
    args = ap.parse_args()
    app = build_app(args_for(args.flight, particles=1000, classroom=True, target=args.target,
                             aircraft=args.aircraft))
    try:
        room = app.classroom
        assert room is not None
        (alone,) = join(app, ("/", None))  # a tab of its own: the baseline
        alone.tools.follow_box.value = False  # type: ignore[union-attr]
        (lead,) = join(app, ("/", f"viz_app_lead={room.token}"))
        t0 = time.perf_counter()
        followers = join(app, *[("/", None)] * args.clients)
        print(f"{args.clients} followers connected in {time.perf_counter() - t0:.1f} s")
        wait_for(lambda: all(f.wind.settings == lead.wind.settings for f in followers), 300)

        base, push, runs, seek = [], [], [], []
        for i, alpha in enumerate((1.0, 2.0, 3.0, 1.5, 2.5)):
            t = time.perf_counter()
            with alone.lock:
                alone.wind.controls.alpha.value = alpha + 0.05  # not in the cache yet
            base.append(time.perf_counter() - t)
            before = app.data.cache.wind_runs
            t = time.perf_counter()
            with lead.lock:
                lead.wind.controls.alpha.value = alpha
            wait_for(lambda a=alpha: all(f.wind.settings.alpha == a for f in followers), 300)
            push.append(time.perf_counter() - t)
            runs.append(app.data.cache.wind_runs - before)
            t = time.perf_counter()
            with lead.lock:
                lead.playback.seek(300 + 200 * i)
            wait_for(lambda s=300 + 200 * i: all(f.playback.time_s == s for f in followers),
                     300)
            seek.append(time.perf_counter() - t)
        med = statistics.median
        print(f"load average {os.getloadavg()[0]:.1f}; {args.flight.name}, "
              f"{args.clients} followers, median of {len(push)}")
        print(f"one tab's own α change (baseline): {med(base):.2f} s")
        print(f"lead's α change to all followers: {med(push):.2f} s "
              f"({med(push) / med(base):.1f}× the baseline, {med(push) / args.clients:.3f} s "
              f"per follower); wind runs per change: {sorted(set(runs))}")
        print(f"lead's seek to all followers: {med(seek):.2f} s")
    finally:
        app.stop()


if __name__ == "__main__":
    main()
