"""A class on one server: 30 tabs (websocket clients, no browser) open the same file.

For each tab: the time from opening the websocket to its scene and GUI drawn (the session
built: viser sends the scene as it is drawn), and after the last one the time to the first mass
snapshot of a 31st tab with 30 connected. The server's resident memory (VmRSS) before and after.
Two modes, each in its own subprocess so memory is not carried over: ``shared`` (the app:
tabs share the runs of the same settings) and ``isolated`` (every tab computes its own runs, as
before the run cache), the baseline the ratios are against. Prints the machine's load average:
on a shared 2-core machine the figures move with it.

    python -m benchmarks.bench_tabs [--clients 30] [--flight F] [--particles N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCHIPHOL = ROOT / "sample_flights" / "schiphol_20170111_1200-1300UTC.csv.gz"


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def one_mode(mode: str, clients: int, flight: Path, particles: int, target: str | None,
             aircraft: str | None) -> dict:
    from tests.viz_app.conftest import args_for
    from tests.viz_app.fake_client import FakeClient
    from viz_app.server.serve import build_app
    from viz_app.shared.run_cache import RunCache

    class Isolated(RunCache):  # every ask computes anew
        def wind(self, settings, compute):
            self.wind_runs += 1
            return compute()

        def mass(self, key):
            return super().mass(("isolated", self.mass_runs, key))

    app = build_app(args_for(flight, particles=particles, target=target, aircraft=aircraft))
    if mode == "isolated":
        app.data.cache = Isolated()
    rss0 = rss_mb()
    times, conns = [], []

    def open_tab() -> tuple[float, object]:
        before = set(app.sessions)
        t0 = time.perf_counter()
        c = FakeClient(app.port)
        conns.append(c)
        while not set(app.sessions) - before:
            time.sleep(0.005)
        dt = time.perf_counter() - t0
        (cid,) = set(app.sessions) - before
        return dt, app.sessions[cid]

    try:
        for _ in range(clients):
            dt, _s = open_tab()
            times.append(dt)
        dt, s = open_tab()
        t0 = time.perf_counter()
        while not s.mass.runner.snapshots and not s.mass.runner.error and s.mass.available:
            time.sleep(0.01)
            if time.perf_counter() - t0 > 300:
                break
        first_mass = time.perf_counter() - t0 + dt
        return {"mode": mode, "clients": clients, "first_scene_s": times,
                "last_tab_scene_s": dt, "last_tab_first_mass_s": first_mass,
                "rss_mb_before": rss0, "rss_mb_after": rss_mb(),
                "wind_runs": app.data.cache.wind_runs, "mass_runs": app.data.cache.mass_runs}
    finally:
        for c in conns:
            c.close()
        app.stop()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=30)
    ap.add_argument("--flight", type=Path, default=SCHIPHOL)
    ap.add_argument("--particles", type=int, default=10000)
    ap.add_argument("--target", default="4851b3")
    ap.add_argument("--aircraft", default="A320")
    ap.add_argument("--mode", choices=("shared", "isolated"))
    a = ap.parse_args()
    if a.mode:
        print(json.dumps(one_mode(a.mode, a.clients, a.flight, a.particles, a.target,
                                  a.aircraft)))
        return
    print(f"load average {os.getloadavg()[0]:.1f}; {a.clients} tabs on {a.flight.name}, "
          f"{a.particles} particles, target {a.target} as {a.aircraft}")
    out = {}
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    for mode in ("shared", "isolated"):
        res = subprocess.run([sys.executable, "-m", "benchmarks.bench_tabs", "--mode", mode,
                              "--clients", str(a.clients), "--flight", str(a.flight),
                              "--particles", str(a.particles), "--target", a.target,
                              "--aircraft", a.aircraft], cwd=ROOT, env=env,
                             capture_output=True, text=True, check=True)
        r = json.loads(res.stdout.strip().splitlines()[-1])
        out[mode] = r
        ts = r["first_scene_s"]
        print(f"{mode:>8}: tab to scene median {statistics.median(ts):.2f} s, max {max(ts):.2f} s"
              f"; tab {a.clients + 1} with {a.clients} connected: scene "
              f"{r['last_tab_scene_s']:.2f} s, first mass step {r['last_tab_first_mass_s']:.2f} s"
              f"; server RSS {r['rss_mb_before']:.0f} → {r['rss_mb_after']:.0f} MB; wind runs "
              f"{r['wind_runs']}, mass runs {r['mass_runs']}")
    s, i = out["shared"], out["isolated"]
    scene = statistics.median(i["first_scene_s"]) / statistics.median(s["first_scene_s"])
    grow_i = i["rss_mb_after"] - i["rss_mb_before"]
    grow_s = max(1.0, s["rss_mb_after"] - s["rss_mb_before"])
    print(f"ratio isolated/shared: median tab-to-scene {scene:.1f}×, memory growth "
          f"{grow_i / grow_s:.1f}×")
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
