"""Resampling speed: core.resampling against filterpy.monte_carlo, same weights, same run.

    .venv/bin/python -m benchmarks.bench_resampling [--sizes 10000,100000,1000000] [--repeats 5]

Weights are a particle filter's typical after an informative observation: exp(−½ z²) with
z ~ N(0, 3²), normalised (ESS ≈ 0.43 N). Times are the best of ``--repeats`` runs (filterpy at 10⁶:
best of 3, it takes ~0.4 s a call). filterpy's functions draw from numpy's legacy global state.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from filterpy import monte_carlo as fp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.report import record
from benchmarks.timing import best_time_s
from core.resampling import RESAMPLERS, effective_sample_size

FILTERPY = {
    "residual": fp.residual_resample,
    "systematic": fp.systematic_resample,
    "stratified": fp.stratified_resample,
    "multinomial": fp.multinomial_resample,
}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="10000,100000,1000000")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    np.random.seed(0)  # noqa: NPY002 - filterpy uses the legacy global state
    print(f"numpy {np.__version__}; best of {args.repeats} (filterpy at 1e6: best of 3)")
    print(f"{'N':>9} {'scheme':<20} {'ours ms':>9} {'filterpy ms':>12} {'speed-up':>9}")
    for N in (int(s) for s in args.sizes.split(",")):
        w = np.exp(-0.5 * (3.0 * rng.standard_normal(N)) ** 2)
        w /= w.sum()
        print(f"{'':>9} ESS = {effective_sample_size(w):,.0f}")
        for name, scheme in RESAMPLERS.items():
            ours = best_time_s(lambda s=scheme, w=w: s(w, rng), args.repeats)
            if name in FILTERPY:
                reps = 3 if N >= 1_000_000 else args.repeats
                theirs = best_time_s(lambda f=FILTERPY[name], w=w: f(w), reps)
                print(f"{N:>9,} {name:<20} {ours * 1e3:>9.2f} {theirs * 1e3:>12.1f} "
                      f"{theirs / ours:>8.1f}x")
                record("resampling", f"{name}, {N:,} weights", ours * 1e3, "ms",
                       baseline="filterpy", ratio=theirs / ours)
            else:
                print(f"{N:>9,} {name:<20} {ours * 1e3:>9.2f} {'-':>12} {'-':>9}")


if __name__ == "__main__":
    main()
