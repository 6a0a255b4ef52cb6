"""``viz-app reproduce wind|mass --out DIR``: rerun the papers' experiments, write a report.

``OUT`` gets ``report.md``, PNG figures, ``results.json`` (every round's raw numbers, no
timings, so it does not depend on the workers) and ``rounds/`` (one file per finished round,
the resume point). ``OUT/config.json`` records the sizes: a run into a folder of another
configuration is refused rather than mixing rounds of two. ``--report-only`` computes nothing:
it reports the rounds finished so far (a long run looked at while it goes on, or after a stop),
marked as partial.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from core import ParameterError
from reproduce import figures, report
from reproduce.runner import (
    Round,
    dask_client,
    finished_rounds,
    require_dask,
    run_rounds,
    write_atomic,
)
from viz_app.shared.arg_types import positive_int

SAMPLES = Path(__file__).resolve().parents[2] / "sample_flights"
DEFAULT_WIND_FLIGHT = SAMPLES / "sample.csv"
# Rounds per experiment and particles: --quick fits a few minutes on 2 cores; else the papers'.
WIND_SIZES = {"quick": {"noise": 10, "holdout": 5}, "full": {"noise": 100, "holdout": 20}}
MASS_SIZES = {"quick": {"va": 2, "table_v": 10, "real": 3, "particles": 10_000},
              "full": {"va": 1, "table_v": 500, "real": 30, "particles": 1_000_000}}
MAX_ROUNDS = 100_000
MAX_PARTICLES = 10_000_000




def add_reproduce_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("experiment", choices=("wind", "mass"),
                        help="wind: in 't Veld et al. IV.B; mass: Sun et al. V.A, V.C, VI, VII.A")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="folder of the report (created; an earlier run there is resumed)")
    parser.add_argument("--flight", type=Path, help="wind: a multi-aircraft flight file "
                        "(default: sample_flights/sample.csv); mass: a real flight with a "
                        "recorded mass to add to the bundled one")
    parser.add_argument("--quick", action="store_true",
                        help="fewer rounds and particles: a few minutes on 2 cores")
    parser.add_argument("--rounds", type=lambda s: positive_int(s, MAX_ROUNDS), metavar="R",
                        help="rounds of every round-based experiment (default: by --quick)")
    parser.add_argument("--particles", type=lambda s: positive_int(s, MAX_PARTICLES),
                        metavar="N", help="mass: particles per run (default: by --quick)")
    parser.add_argument("--kernel", default="liu-west", choices=("liu-west", "paper"),
                        help="mass: kernel on m and η (default liu-west; paper: eq. 40)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="an existing Dask scheduler (default: a local cluster)")
    parser.add_argument("--workers", type=lambda s: positive_int(s, 1024), metavar="N",
                        help="local cluster size (default: all cores)")
    parser.add_argument("--report-only", action="store_true",
                        help="compute nothing: report the rounds already in --out (partial)")


def _prepare_out(out: Path, config: dict[str, Any], report_only: bool = False) -> None:
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out {out}: exists and is not a folder")
    cfg = out / "config.json"
    if report_only and not cfg.exists():
        raise ParameterError(f"--out {out}: no run of `viz-app reproduce` there to report on")
    if cfg.exists():
        try:
            old = json.loads(cfg.read_text())
        except (OSError, ValueError):
            raise ParameterError(f"--out {out}: config.json is unreadable; choose another "
                                 "folder") from None
        if old != config:
            diff = ", ".join(f"{k} {old.get(k)!r} there, {v!r} here" for k, v in config.items()
                             if old.get(k) != v)
            raise ParameterError(f"--out {out} holds rounds of another configuration ({diff}): "
                                 "choose another folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(cfg, json.dumps(config, indent=1) + "\n")
    except OSError as exc:
        raise ParameterError(f"--out {out}: cannot write ({exc.strerror})") from None


def _rounds(rounds: Sequence[Round], args: argparse.Namespace, label: str
            ) -> tuple[list[dict[str, Any]], int, float, tuple[int, int] | None]:
    """(records, rounds computed now, seconds, (finished, all) when the report is partial)."""
    t = time.perf_counter()
    if args.report_only:
        done = finished_rounds(rounds, args.out)
        records = [done[k] for k in ((r.experiment, r.model, r.index) for r in rounds)
                   if k in done]
        if not records:
            raise ParameterError(f"--out {args.out}: no finished rounds yet to report on")
        print(f"{label}: reporting {len(records)} of {len(rounds)} rounds (--report-only)",
              file=sys.stderr)
        return records, 0, time.perf_counter() - t, (len(records), len(rounds))
    try:
        with dask_client(args.scheduler, args.workers) as client:
            records, computed = run_rounds(rounds, args.out, client, label)
    except KeyboardInterrupt:
        kept = len(finished_rounds(rounds, args.out))
        raise KeyboardInterrupt(f"{kept} of {len(rounds)} rounds are kept in "
                                f"{args.out / 'rounds'}; the same command resumes, "
                                "--report-only reports them") from None
    return records, computed, time.perf_counter() - t, None


def _finish(out: Path, config: dict[str, Any], records: list[dict[str, Any]],
            summary: dict[str, Any], extra: dict[str, Any]) -> None:
    results = {"config": config, "version": report.project_version(), "summary": summary,
               "rounds": [{k: v for k, v in r.items() if k != "wall_s"} for r in records],
               **extra}
    write_atomic(out / "results.json", json.dumps(_finite(results), indent=1,
                                                  allow_nan=False) + "\n")


def _finite(x: Any) -> Any:
    """NaN (a trace without a report in a second) as null: JSON has no NaN."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return x


def _reproduce_wind(args: argparse.Namespace) -> int:
    from core import load_flight
    from core.wind import wind_observations
    from reproduce import wind

    path = args.flight or DEFAULT_WIND_FLIGHT
    flight = load_flight(path)
    obs = wind_observations(flight)
    if len(set(obs.icao24)) < 2:
        raise ParameterError(f"{path}: reproduce wind needs wind reports of at least two "
                             f"aircraft; the file has {len(set(obs.icao24))}")
    sizes = dict(WIND_SIZES["quick" if args.quick else "full"])
    if args.rounds:
        sizes = {k: args.rounds for k in sizes}
    config = {"experiment": "wind", "flight": str(path), "quick": bool(args.quick), **sizes}
    _prepare_out(args.out, config, args.report_only)
    rounds = wind.wind_rounds(Path(path), sizes)
    records, computed, wall, partial = _rounds(rounds, args, "reproduce wind")
    summary = wind.summarise(records)
    tr = wind.traces(Path(path))
    figs = {"Fig. 12": figures.fig12(tr, args.out / "fig12_bin_traces.png"),
            "Fig. 13": figures.fig13(tr, summary, args.out / "fig13_profile_rms.png")}
    _finish(args.out, config, records, summary, {"fig12_13": tr})
    write_atomic(args.out / "report.md",
                 report.wind_report(config, summary, figs, wall, computed, partial))
    _print_done(args.out, [
        f"  filtered RMS {row['filtered']['rms_ms_mean']:.2f} m/s ({cfg}) beside the paper's "
        f"{wind.PAPER_RMS_MS} m/s" for cfg, row in summary["noise"].items()])
    return 0


def _flight_key(path: Path) -> str:
    """A bundled flight by its file name (so that another checkout resumes the same run), any
    other by its full path."""
    return path.name if path.parent == SAMPLES else str(path.resolve())


def _reproduce_mass(args: argparse.Namespace) -> int:
    from reproduce import mass

    size = MASS_SIZES["quick" if args.quick else "full"]
    sizes = {k: v for k, v in size.items() if k != "particles"}
    if args.rounds:
        sizes = {k: args.rounds for k in sizes}
    particles = args.particles or size["particles"]
    real = [SAMPLES / name for name in mass.REAL_FLIGHTS]
    if args.flight is not None:
        if not args.flight.is_file():
            raise ParameterError(f"--flight {args.flight}: not a file")
        real.append(args.flight)
    config = {"experiment": "mass", "quick": bool(args.quick), "particles": particles,
              "kernel": args.kernel, "real_flights": [_flight_key(p) for p in real], **sizes}
    _prepare_out(args.out, config, args.report_only)
    rounds = mass.mass_rounds(sizes, particles, args.kernel, real)
    records, computed, wall, partial = _rounds(rounds, args, "reproduce mass")
    summary = mass.summarise(records)
    ridge = mass.ridge_profiles()
    va: dict[str, list[dict[str, Any]]] = {}
    for rec in records:
        if rec["experiment"] == "va":
            va.setdefault(rec["model"], []).append(rec["result"])
    out = args.out
    figs: dict[str, str] = {}  # a partial report draws what has rounds
    if va:
        figs["Fig. 3"] = figures.fig3(va, out / "fig3_va_distributions.png",
                                      (mass.VA_MASS_KG, mass.VA_ETA))
    if summary["table_v"]:
        figs["Table V"] = figures.table_v(summary["table_v"], mass.PAPER_TABLE_V,
                                          out / "table_v_uncertainty.png")
    figs["Fig. 9"] = figures.fig9(ridge, out / "fig9_eta_vs_mass.png")
    if va:
        figs["Fig. 11"] = figures.fig11(va, out / "fig11_mass_eta.png")
    if summary["real"]:
        figs["VI"] = figures.real_errors(summary["real"], mass.PAPER_VI["mae_pct"],
                                         out / "vi_real_errors.png")
    _finish(out, config, records, summary, {"ridge": ridge})
    write_atomic(out / "report.md",
                 report.mass_report(config, summary, figs, wall, computed, partial))
    lines = [f"  Table V {m}: 2σ̄ m {r['two_sigma_m_kg']:,.0f} kg beside the paper's "
             f"{mass.PAPER_TABLE_V[m][0]:,.0f} kg" for m, r in summary["table_v"].items()]
    if "real_all" in summary:
        lines.append(f"  VI: mean absolute error {summary['real_all']['mae_pct']:.1f} % beside "
                     f"the paper's {mass.PAPER_VI['mae_pct']} %")
    _print_done(out, lines)
    return 0


def _print_done(out: Path, lines: list[str]) -> None:
    print(f"wrote {out / 'report.md'}, results.json and the figures")
    print("\n".join(lines))


def run_reproduce(args: argparse.Namespace) -> int:
    if not args.report_only:
        require_dask()  # before any work: one line naming the extra (docs/getting-started.md)
    if args.experiment == "wind":
        return _reproduce_wind(args)
    return _reproduce_mass(args)
