"""Every benchmark, one after the other, each in its own process; then one table of figures.

    .venv/bin/python benchmarks/run_all.py [--skip browser,particle_filter] [--only wind]

Runs ``benchmarks/bench_*.py`` (each prints its own report as it goes) with one BLAS thread,
gathers the rows they :func:`benchmarks.report.record`, and prints them as one table: the
figure, and its ratio against the baseline measured in the same process (the machines are
shared and noisy: compare ratios, not absolute times). A benchmark that fails, or records
nothing, is listed with its exit status. Exit status 1 if any benchmark failed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

from benchmarks.machine import describe  # noqa: E402
from benchmarks.report import RESULTS_ENV  # noqa: E402


def discover() -> dict[str, Path]:
    """name ("wind" for bench_wind.py) -> path, in name order."""
    return {p.stem.removeprefix("bench_"): p for p in sorted(HERE.glob("bench_*.py"))}


def run_one(name: str, path: Path, results: Path) -> tuple[int, float]:
    env = dict(os.environ, **{RESULTS_ENV: str(results), "OPENBLAS_NUM_THREADS": "1",
                              "PYTHONPATH": str(ROOT)})
    print(f"\n===== {name} ({path.relative_to(ROOT)}) =====", flush=True)
    t0 = time.perf_counter()
    rc = subprocess.call([sys.executable, "-m", f"benchmarks.{path.stem}"], cwd=ROOT, env=env)
    return rc, time.perf_counter() - t0


def _vs(ratio: float | None, baseline: str | None) -> str:
    if ratio is None:
        return ""
    if ratio >= 1.0:
        return f"{ratio:.1f}x faster than {baseline}"
    return f"{1.0 / ratio:.1f}x slower than {baseline}"


def table(rows: list[dict], status: dict[str, tuple[int, float]]) -> str:
    head = ("benchmark", "measure", "value", "vs baseline")
    body = []
    for r in rows:
        vs = _vs(r["ratio"], r["baseline"])
        value = float(r["value"])
        text = f"{value:,.0f}" if abs(value) >= 100 else f"{value:.3g}"
        body.append((str(r["benchmark"]), str(r["measure"]), f"{text} {r['unit']}", vs))
    recorded = {str(r["benchmark"]) for r in rows}
    for name, (rc, wall) in status.items():
        if rc != 0:
            body.append((name, f"FAILED (exit status {rc})", f"{wall:.0f} s", ""))
        elif name not in recorded:
            body.append((name, "printed above (records no rows)", f"{wall:.0f} s", ""))
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h)
              for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)).rstrip(),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)).rstrip()
              for b in body]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    found = discover()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip", default="", help="comma-separated names, e.g. browser")
    parser.add_argument("--only", default="", help="comma-separated names to run")
    args = parser.parse_args(argv)
    skip = {s for s in args.skip.split(",") if s}
    only = {s for s in args.only.split(",") if s}
    unknown = (skip | only) - set(found)
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(sorted(unknown))}; known: "
                     + ", ".join(found))
    chosen = {n: p for n, p in found.items() if n not in skip and (not only or n in only)}
    status: dict[str, tuple[int, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        results = Path(tmp) / "rows.jsonl"
        results.touch()
        for name, path in chosen.items():
            status[name] = run_one(name, path, results)
        rows = [json.loads(line) for line in results.read_text().splitlines() if line]
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"\n===== all benchmarks: {describe()}; load average {load} =====")
    print(table(rows, status))
    return 1 if any(rc != 0 for rc, _ in status.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
