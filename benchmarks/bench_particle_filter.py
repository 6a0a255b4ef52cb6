"""One full mass-filter step (propagate, kernel, weight, resample) at 10k, 100k and 1M particles.

Compared in the same run with a straightforward numpy step of the same model (float64, no
in-place arithmetic, ``rng.choice``-style multinomial resampling, openap-free but otherwise the
same equations) and with filterpy's resamplers. Prints particle-steps/s and the peak memory of
the 1M-particle filter (tracemalloc: numpy allocations).

    .venv/bin/python -m benchmarks.bench_particle_filter
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

from benchmarks.report import record
from core.mass.filter import FilterParams, initialise, step
from core.mass.noise import NOISE_MODELS
from core.mass.performance import isa_density, performance
from core.mass.segment import climb_segment
from core.mass.simulate import simulate_climb
from core.resampling import resample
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


def bench(n: int, obs: list) -> tuple[float, float, float]:
    """Seconds per step over the same climb from the same initial particles: this filter
    (median, mean; the default Liu–West kernel) and the naive step (median)."""
    p = FilterParams(perf=PERF, noise=NOISE_MODELS["n2"], particles=n, kernel="liu-west")
    rng = np.random.default_rng(0)
    state = initialise(obs[0], p, rng)
    sp = state.particles
    x = {k: getattr(sp, f).astype(np.float64) for k, f in (
        ("m", "mass_kg"), ("eta", "eta"), ("x", "x_m"), ("y", "y_m"), ("z", "z_m"),
        ("vax", "vax_ms"), ("vay", "vay_ms"), ("vz", "vz_ms"), ("vwx", "vwx_ms"),
        ("vwy", "vwy_ms"))}
    var = NOISE_MODELS["n2"].sigmas ** 2
    steps = range(1, len(obs)) if n < 1_000_000 else range(1, 40)
    ours, naive = [], []
    for k in steps:
        t = time.perf_counter()
        state, _ = step(state, obs[k], p, rng)
        ours.append(time.perf_counter() - t)
        y = obs[k].vector
        y[:2] -= state.origin_xy
        t = time.perf_counter()
        x = naive_step(x, y, var, rng)
        naive.append(time.perf_counter() - t)
    ours, naive = ours[3:], naive[3:]  # the first steps also pay for first allocations
    return float(np.median(ours)), float(np.mean(ours)), float(np.median(naive))


def main() -> None:
    obs = observations()
    print("one mass-filter step (propagate, kernel, weight, resample), B737, Σn2, residual, "
          "Liu-West kernel; median and mean over a climb (1M: its first 40 s)")
    print(f"{'N':>9} {'median ms':>10} {'mean ms':>8} {'M p-steps/s':>12} {'naive ms':>9} "
          f"{'M p-steps/s':>12} {'speed-up':>8}")
    for n in (10_000, 100_000, 1_000_000):
        t_med, t_mean, t_naive = bench(n, obs)
        print(f"{n:>9} {1e3 * t_med:>10.1f} {1e3 * t_mean:>8.1f} {n / t_med / 1e6:>12.2f} "
              f"{1e3 * t_naive:>9.1f} {n / t_naive / 1e6:>12.2f} {t_naive / t_med:>7.1f}x")
        record("particle_filter", f"one step, {n:,} particles (median)", 1e3 * t_med, "ms",
               baseline="naive numpy step", ratio=t_naive / t_med)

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
