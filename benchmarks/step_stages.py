"""The compiled 1M-particle step by stage, against the machine's copy bandwidth.

Each stage of ``filter.step`` is timed on its own, in turn, from the same cloud (median of
``REPEAT``; the pass as ``filter.propagate_weigh`` less the moments it computes first), with
the bytes it must move through memory inside the step: the particles' ten float32 states, the
log-weights, the float64 weights, the ancestors. The rows indented run at the same time as
another and are not added to the step: the moments and the predictive check on one core while
the resampling runs on the other (``filter.BESIDE_MIN``), the draws inside the pass. The bound
is those bytes at the copy bandwidth measured here (``np.copyto`` between two 256 MB arrays,
read + write), so "× bound" says how far a stage is from the memory bound. The draws take no
memory inside the pass (they stay in cache, ``normals.SUB`` particles at a time); they are also
timed alone, on one thread, as the pass's own drawing code.

    .venv/bin/python -m benchmarks.step_stages
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

import core.mass.fused as fused
import core.mass.fused_resample as fused_resample
from core.mass.consistency import predictive_pit
from core.mass.filter import FilterParams, FilterState, initialise, propagate_weigh, step
from core.mass.kernel import liu_west_moments
from core.mass.noise import NOISE_MODELS
from core.mass.normals import compiled_step_normals, step_key
from core.mass.step_weights import cloud_moments, normalise

REPEAT = 9
MB = 1e6


def copy_bandwidth(nbytes: int = 256 * 2 ** 20) -> float:
    """Bytes per second read plus written by ``np.copyto`` beyond the caches (best of 5)."""
    a = np.ones(nbytes // 4, dtype=np.float32)
    b = np.zeros_like(a)
    best = np.inf
    for _ in range(5):
        t = time.perf_counter()
        np.copyto(b, a)
        best = min(best, time.perf_counter() - t)
    return 2 * a.nbytes / best


def _median(fn: Callable[[], object]) -> float:
    fn()
    times = []
    for _ in range(REPEAT):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def stage_times(state: FilterState, obs: list, params: FilterParams, k: int
                ) -> list[tuple[str, float, float]]:
    """(stage, seconds, bytes moved inside the step) for the step from ``state`` to obs[k]."""
    n = len(state.particles)
    p = state.particles
    y = obs[k].vector
    y[:2] -= state.origin_xy
    var = params.noise.sigmas ** 2
    cond = params.conditions(obs[k])
    key = step_key(np.random.default_rng(k))
    every = max(1, -(-n // params.display_max))
    prior, logw, _, _ = propagate_weigh(p, params, 1.0, cond, key, y, var, None, every)
    w, _ = normalise(logw)
    ancestors = fused_resample.residual(w, np.random.default_rng(0))
    s4, s8 = 4 * n, 8 * n  # one float32 and one float64 array
    with_threads = fused.threads()
    moments = _median(lambda: liu_west_moments(p.mass_kg, p.eta, params, None))
    both = _median(lambda: propagate_weigh(p, params, 1.0, cond, key, y, var, None, every))
    rows = [
        ("Liu–West moments (m, η)", moments, 2 * s4),
        ("pass: draws, ρ, propagate, kernel, weigh (*)", both - moments, 20 * s4),
        ("weights (exp, sum, divide)", _median(lambda: normalise(logw)), s4 + 3 * s8),
        ("  ESS, mean and σ of m, η (beside the resampling)",
         _median(lambda: cloud_moments(w, prior.mass_kg, prior.eta)), s8 + 2 * s4),
        ("  predictive PIT (beside the resampling)",
         _median(lambda: predictive_pit(prior, y, var, None)), 0),
        ("resample: residual ancestors", _median(
            lambda: fused_resample.residual(w, np.random.default_rng(0))), 2 * s8),
        ("gather the ten states", _median(lambda: fused_resample.take(prior, ancestors)),
         20 * s4 + s8),
    ]
    fused.numba.set_num_threads(1) if fused.AVAILABLE else None
    try:
        draws = _median(lambda: compiled_step_normals(key, n))
    finally:
        if fused.AVAILABLE:
            fused.numba.set_num_threads(with_threads)
    rows.append(("  draws alone, one thread (in the pass above)", draws, 0))
    return rows


def print_stage_table(obs: list, params: FilterParams, k: int = 5) -> float:
    """Print the stage table for the step to obs[k]; return the measured step (s)."""
    rng = np.random.default_rng(0)
    state = initialise(obs[0], params, rng)
    for j in range(1, k):
        state, _ = step(state, obs[j], params, rng)
    steps = []
    for _ in range(REPEAT):
        t = time.perf_counter()
        step(state, obs[k], params, rng)
        steps.append(time.perf_counter() - t)
    whole = float(np.median(steps))
    rows = stage_times(state, obs, params, k)
    bw = copy_bandwidth()
    print(f"\nthe {len(state.particles):,}-particle step by stage (median of {REPEAT}; "
          f"{fused.threads()} threads); copy bandwidth {bw / 1e9:.1f} GB/s (read + write)")
    print(f"{'stage':<50} {'ms':>7} {'share':>6} {'MB moved':>9} {'bound ms':>9} {'× bound':>8}")
    timed = 0.0
    for name, sec, nbytes in rows:
        bound = nbytes / bw
        alone = name.startswith("  ")
        timed += 0.0 if alone else sec
        ratio = f"{sec / bound:8.1f}" if bound else f"{'-':>8}"
        share = f"{'':>6}" if alone else f"{sec / whole:6.0%}"
        print(f"{name:<50} {1e3 * sec:7.1f} {share} {nbytes / MB:9.0f} {1e3 * bound:9.2f} "
              f"{ratio}")
    moved = sum(b for name, _, b in rows if not name.startswith("  "))
    rest = whole - timed
    if rest >= 0.0:
        print(f"{'rest of the step (snapshot, copies)':<50} {1e3 * rest:7.1f} "
              f"{rest / whole:6.0%}")
    else:  # each stage timed alone is a little slower than inside the step
        print(f"{'rest of the step (snapshot, copies)':<50} {'-':>7} {'':>6}   (the stages "
              f"timed alone add up to {-1e3 * rest:.1f} ms more than the whole step)")
    print(f"{'whole step':<50} {1e3 * whole:7.1f} {1:6.0%} {moved / MB:9.0f} "
          f"{1e3 * moved / bw:9.2f} {whole / (moved / bw):8.1f}")
    print("(*) filter.propagate_weigh less the row above, which it computes first; the pass "
          "also writes the display subsample")
    return whole


if __name__ == "__main__":
    from benchmarks.bench_particle_filter import PERF, observations
    from benchmarks.machine import Steal, describe
    from core.threads import limit_blas_threads

    limit_blas_threads()
    print(describe())
    with Steal() as stolen:
        print_stage_table(observations(), FilterParams(perf=PERF, noise=NOISE_MODELS["n2"],
                                                       particles=1_000_000, kernel="liu-west"))
    print(stolen)
