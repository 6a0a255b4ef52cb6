"""One full mass-filter step (propagate, kernel, weight, resample) at 10k, 100k and 1M particles.

The compiled step (``core.mass.fused``, numba; on numba's threads, and on one thread) against the
numpy step it is tested against (``FilterParams(compiled=False)``), in turn at every step of the
same climb, BLAS limited to one thread as the ``viz-app`` command does. Compared also
with a straightforward numpy step of the same model (float64, no
in-place arithmetic, ``rng.choice``-style multinomial resampling, openap-free but otherwise the
same equations) and with filterpy's resamplers. Prints particle-steps/s, the 1M-particle step
by stage against the machine's copy bandwidth (``benchmarks.step_stages``) and the peak memory
of the 1M-particle filter (tracemalloc: numpy allocations).

    .venv/bin/python -m benchmarks.bench_particle_filter
"""

from __future__ import annotations

import os
import time
import tracemalloc
from dataclasses import replace

import numpy as np

import core.mass.fused as fused
from benchmarks.machine import Steal, describe
from benchmarks.report import record
from benchmarks.step_stages import print_stage_table
from core.mass.filter import FilterParams, initialise, run_mass_filter, step
from core.mass.noise import NOISE_MODELS
from core.mass.performance import isa_density, performance
from core.mass.segment import climb_segment
from core.mass.simulate import simulate_climb
from core.resampling import resample
from core.threads import limit_blas_threads
from core.units import G0

PERF = performance("B737")


def observations():
    import tempfile
    from pathlib import Path

    from core.flight import load_flight

    path = Path(tempfile.mkdtemp()) / "sim.csv"
    simulate_climb("B737", 60000.0, 0.96, noise="n2", seed=0).to_csv(path, index=False)
    return climb_segment(load_flight(path), "5ab737").observations


def naive_step(x: dict[str, np.ndarray], y: np.ndarray, var: np.ndarray,
               rng: np.random.Generator) -> dict[str, np.ndarray]:
    """The same step written plainly: float64, new arrays everywhere, rng.choice resampling."""
    n = x["m"].size
    va = np.sqrt(x["vax"] ** 2 + x["vay"] ** 2)
    v = np.sqrt(va ** 2 + x["vz"] ** 2)
    q = 0.5 * isa_density(x["z"]) * v ** 2 * PERF.wing_area_m2
    d = q * PERF.cd0 + PERF.k * (x["m"] * G0) ** 2 / q
    a = (x["eta"] * PERF.climb_thrust(x["z"], v) - d) / x["m"] - G0 * x["vz"] / v
    new = {
        "m": x["m"], "eta": x["eta"],
        "x": x["x"] + x["vax"] + x["vwx"], "y": x["y"] + x["vay"] + x["vwy"],
        "z": x["z"] + x["vz"],
        "vax": x["vax"] + a * x["vax"] / va, "vay": x["vay"] + a * x["vay"] / va,
        "vz": 0.9989 * x["vz"] + 0.3687 * rng.standard_normal(n),
        "vwx": 1.0005 * x["vwx"] + 0.2004 * rng.standard_normal(n),
        "vwy": 1.0009 * x["vwy"] + 0.2084 * rng.standard_normal(n),
    }
    new["m"] = new["m"] + 130.0 * rng.standard_normal(n)
    new["eta"] = new["eta"] + 0.0006 * rng.standard_normal(n)
    dpsi = np.radians(1.0) * rng.standard_normal(n)
    vax = new["vax"] * np.cos(dpsi) + new["vay"] * np.sin(dpsi)
    new["vay"] = new["vay"] * np.cos(dpsi) - new["vax"] * np.sin(dpsi)
    new["vax"] = vax
    h = [new["x"], new["y"], new["z"], new["vax"] + new["vwx"], new["vay"] + new["vwy"],
         new["vz"], new["vwx"], new["vwy"]]
    logw = -0.5 * sum((hj - yj) ** 2 / vj for hj, yj, vj in zip(h, y, var, strict=True))
    w = np.exp(logw - logw.max())
    w /= w.sum()
    idx = rng.choice(n, size=n, p=w)
    return {k: arr[idx] for k, arr in new.items()}


def time_it(fn, repeat: int) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t) / repeat


def one_thread():
    """A context in which the compiled step runs on one numba thread."""
    import contextlib

    @contextlib.contextmanager
    def ctx():
        before = fused.numba.get_num_threads()
        fused.numba.set_num_threads(1)
        try:
            yield
        finally:
            fused.numba.set_num_threads(before)

    return ctx() if fused.AVAILABLE else contextlib.nullcontext()


def bench(n: int, obs: list) -> dict[str, float]:
    """Seconds per step over the same climb from the same initial particles, the four in
    turn at every step (so they share the machine's load): the compiled step on numba's threads
    and on one thread, the numpy step, the naive step (medians; the default Liu–West kernel),
    and the CPU time of the compiled steps and the numpy step (median, all threads)."""
    p = FilterParams(perf=PERF, noise=NOISE_MODELS["n2"], particles=n, kernel="liu-west")
    p_numpy = replace(p, compiled=False)
    rng, rng_1, rng_numpy = (np.random.default_rng(0) for _ in range(3))
    state = initialise(obs[0], p, rng)
    state_1 = initialise(obs[0], p, rng_1)
    state_numpy = initialise(obs[0], p_numpy, rng_numpy)
    sp = state.particles
    x = {k: getattr(sp, f).astype(np.float64) for k, f in (
        ("m", "mass_kg"), ("eta", "eta"), ("x", "x_m"), ("y", "y_m"), ("z", "z_m"),
        ("vax", "vax_ms"), ("vay", "vay_ms"), ("vz", "vz_ms"), ("vwx", "vwx_ms"),
        ("vwy", "vwy_ms"))}
    var = NOISE_MODELS["n2"].sigmas ** 2
    steps = range(1, len(obs)) if n < 1_000_000 else range(1, 40)
    times: dict[str, list[float]] = {k: [] for k in (
        "threads", "one", "numpy", "naive", "cpu", "cpu_one", "cpu_numpy")}

    def timed(key: str, cpu_key: str | None, fn, *args):  # type: ignore[no-untyped-def]
        t, c = time.perf_counter(), time.process_time()
        out = fn(*args)
        times[key].append(time.perf_counter() - t)
        if cpu_key:
            times[cpu_key].append(time.process_time() - c)
        return out

    for k in steps:
        state, _ = timed("threads", "cpu", step, state, obs[k], p, rng)
        with one_thread():
            state_1, _ = timed("one", "cpu_one", step, state_1, obs[k], p, rng_1)
        state_numpy, _ = timed("numpy", "cpu_numpy", step, state_numpy, obs[k], p_numpy,
                               rng_numpy)
        y = obs[k].vector
        y[:2] -= state.origin_xy
        x = timed("naive", None, naive_step, x, y, var, rng)
    # first steps: first allocations
    return {k: float(np.median(v[3:])) for k, v in times.items()}


def main() -> None:
    limit_blas_threads()  # as the viz-app command
    obs = observations()
    if fused.AVAILABLE:  # compile (or load the cache) before timing
        list(run_mass_filter(obs[:3], FilterParams(perf=PERF, noise=NOISE_MODELS["n2"],
                                                   particles=100, kernel="liu-west"), 0))
    else:
        print("numba not installed: the compiled column is the numpy step")
    threads = fused.numba.get_num_threads() if fused.AVAILABLE else 1
    layer = fused.numba.threading_layer() if fused.AVAILABLE else "-"
    print("one mass-filter step (propagate, kernel, weight, resample), B737, Σn2, residual, "
          "Liu-West kernel; median over a climb (1M: its first 40 s); "
          f"compiled on {threads} numba threads ({layer}) and on 1; CPU: all threads")
    print(describe())
    print(f"load average before: {os.getloadavg()[0]:.1f}")
    print(f"{'N':>9} {'compiled':>9} {'1 thread':>9} {'numpy':>8} {'speed-up':>8} "
          f"{'1 thread':>8} {'naive':>8} {'speed-up':>8} {'CPU':>6} {'CPU 1 th':>8} "
          f"{'numpy CPU':>9}")
    for n in (10_000, 100_000, 1_000_000):
        with Steal() as stolen:
            r = bench(n, obs)
        t = r["threads"]
        print(f"{n:>9} {1e3 * t:>6.1f} ms {1e3 * r['one']:>6.1f} ms {1e3 * r['numpy']:>5.1f} ms "
              f"{r['numpy'] / t:>7.2f}x {r['numpy'] / r['one']:>7.2f}x "
              f"{1e3 * r['naive']:>5.0f} ms {r['naive'] / t:>7.1f}x {1e3 * r['cpu']:>6.1f} "
              f"{1e3 * r['cpu_one']:>8.1f} {1e3 * r['cpu_numpy']:>9.1f}")
        record("particle_filter", f"one step, {n:,} particles (median)", 1e3 * t, "ms",
               baseline="numpy step", ratio=r["numpy"] / t)
        record("particle_filter", f"one step, {n:,} particles, one thread (median)",
               1e3 * r["one"], "ms", baseline="numpy step", ratio=r["numpy"] / r["one"])
        print(f"{'':>9} {stolen}")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    with Steal() as stolen:
        whole = print_stage_table(obs, FilterParams(perf=PERF, noise=NOISE_MODELS["n2"],
                                                    particles=1_000_000, kernel="liu-west"))
    print(stolen)
    record("particle_filter", "one step, 1,000,000 particles, stage table's run (median)",
           1e3 * whole, "ms")

    print("\nresampling 1M weights (ms)")
    rng = np.random.default_rng(1)
    w = rng.random(1_000_000) ** 8
    w /= w.sum()
    for name in ("residual", "systematic", "stratified", "multinomial"):
        print(f"  {name:<12} {1e3 * time_it(lambda n=name: resample(n, w, rng), 5):8.1f}")
    try:
        from filterpy import monte_carlo as mc

        for name in ("residual_resample", "systematic_resample", "stratified_resample",
                     "multinomial_resample"):
            f = getattr(mc, name)
            print(f"  filterpy {name:<22} {1e3 * time_it(lambda f=f: f(w), 2):8.1f}")
    except ImportError:
        print("  filterpy not installed")

    p = FilterParams(perf=PERF, noise=NOISE_MODELS["n2"], particles=1_000_000, kernel="liu-west")
    rng = np.random.default_rng(0)
    tracemalloc.start()
    state = initialise(obs[0], p, rng)
    for k in range(1, 6):
        state, _ = step(state, obs[k], p, rng)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"\npeak numpy memory, 1M particles, 5 steps: {peak / 2**20:.0f} MiB (tracemalloc)")
    record("particle_filter", "peak numpy memory, 1M particles", peak / 2**20, "MiB")


if __name__ == "__main__":
    main()
