"""Sun et al., sections V.A, V.C (Table V), VI and VII.A, as independent rounds.

* V.A: the simulated B737-700 (60,000 kg, η 0.96, true noise Σn2, zero wind, constant climb
  rate) estimated under the four assumed noise models; the final distributions of m and η
  (Fig. 3) and of η per mass (Fig. 11).
* V.C, Table V: R rounds per assumed model on the same aircraft simulated with the small noise
  Σn1/4² (each σ a quarter of Σn1's); 2·mean σ of the final particles of m and η, in kg and as
  % of MTOW (η: % of 1).
* VI: every real flight with a recorded mass the project has, R rounds each; mass error in %,
  mean and median absolute error against the paper's 4.6 % and 3.0 %, convergence time.
* VII.A: noise-free simulations at fixed mass with η 0.85..1 and at η 0.9 with mass OEW..MTOW:
  distance flown and airspeed (Fig. 9).

A round is one filter run; its seed is the filter seed. The simulated flights are made with a
fixed simulator seed (``SIM_SEED``), so every round of an experiment sees the same data.
On the simulated flights the filter runs as the paper's, without the thrust-model error
allowance σ_T (``SIM_THRUST_ERROR``); on the real flights with the project's default σ_T.
"""

from __future__ import annotations

import dataclasses
import functools
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from core import Flight, load_flight
from core.mass import (
    NOISE_MODELS,
    MassSettings,
    converged_after,
    performance,
    prepare_mass_run,
    run_mass_filter,
    simulate_climb,
)
from reproduce.runner import Round

MODELS = tuple(NOISE_MODELS)  # n1..n4
VA_TYPE, VA_MASS_KG, VA_ETA, VA_NOISE = "B737", 60000.0, 0.96, "n2"  # V.A's aircraft
TABLE_V_SIM_SCALE = 0.25  # Σn1/4²: each σ of Σn1 divided by 4
SIM_SEED = 0
SIM_THRUST_ERROR = 0.0  # V.A, V.C: the paper's filter (no thrust-model error allowance)
HIST_BINS = 40
ETA_RANGE = (0.5, 1.1)

# The paper's numbers, for the report.
PAPER_TABLE_V = {  # model: (2σ̄ m kg, % MTOW, 2σ̄ η, %)
    "n1": (2512.0, 3.18, 0.0413, 4.13),
    "n2": (2840.0, 3.59, 0.0425, 4.25),
    "n3": (4077.0, 5.16, 0.0435, 4.35),
    "n4": (7427.0, 9.40, 0.0474, 4.74),
}
PAPER_VI = {"mae_pct": 4.6, "median_pct": 3.0, "flights": 50, "rounds": 30}

# Real flights with a recorded mass that the project ships (sample_flights/ATTRIBUTION.md).
REAL_FLIGHTS = ("climb_fuelflow_a320.csv", "climb_qar_a320.csv")


@functools.lru_cache(maxsize=8)
def simulated_flight(noise: str, noise_scale: float) -> Flight:
    """The V.A aircraft simulated once per worker process (deterministic: ``SIM_SEED``)."""
    frame = simulate_climb(VA_TYPE, VA_MASS_KG, VA_ETA, noise=noise, seed=SIM_SEED,
                           noise_scale=noise_scale)
    path = Path(tempfile.mkdtemp(prefix="viz-app-reproduce-")) / f"va_{noise}_{noise_scale}.csv"
    frame.to_csv(path, index=False)
    return load_flight(path)


@functools.lru_cache(maxsize=8)
def _real_flight(path: str) -> Flight:
    return load_flight(Path(path))


def _weighted_hist(values: np.ndarray, w: np.ndarray, lo: float, hi: float) -> list[float]:
    h, _ = np.histogram(values, bins=HIST_BINS, range=(lo, hi), weights=w)
    return [float(x) for x in h]


def filter_round(flight: Flight, *, seed: int, noise_model: str, particles: int, kernel: str,
                 histograms: bool = False, thrust_error: float | None = None) -> dict[str, Any]:
    """One filter run: final m, η and their particle σ, convergence, truth, and histograms.

    ``thrust_error``: σ_T of the thrust model (None: the project's default, for real flights;
    0: the paper's filter, for the simulated flights whose thrust is openap's own)."""
    settings = MassSettings(particles=particles, noise_model=noise_model, kernel=kernel)
    if thrust_error is not None:
        settings = dataclasses.replace(settings, thrust_error=thrust_error)
    run = prepare_mass_run(flight, settings)
    seg, params = run.segment, run.params
    t, m, s = [], [], []
    last = None
    for snap in run_mass_filter(seg.observations, params, seed):
        t.append(snap.t - seg.t0)
        m.append(snap.mass_mean_kg)
        s.append(snap.mass_std_kg)
        last = snap
    assert last is not None
    perf = params.perf
    prior_std = (perf.mtow_kg - perf.oew_kg) / np.sqrt(12.0)
    out: dict[str, Any] = {
        "mass_kg": last.mass_mean_kg, "mass_std_kg": last.mass_std_kg, "eta": last.eta_mean,
        "eta_std": last.eta_std,
        "converged_after_s": converged_after(np.array(t), np.array(m), np.array(s), prior_std),
        "truth_mass_kg": seg.truth_mass_kg, "segment_s": float(seg.t1 - seg.t0),
        "oew_kg": perf.oew_kg, "mtow_kg": perf.mtow_kg, "typecode": perf.typecode,
    }
    if histograms:
        w = np.exp(last.log_weights - np.max(last.log_weights))
        w /= w.sum()
        pm, pe = last.particles.mass_kg.astype(float), last.particles.eta.astype(float)
        out["mass_hist"] = _weighted_hist(pm, w, perf.oew_kg, perf.mtow_kg)
        out["eta_hist"] = _weighted_hist(pe, w, *ETA_RANGE)
        h2, _, _ = np.histogram2d(pm, pe, bins=(20, 30), weights=w,
                                  range=((perf.oew_kg, perf.mtow_kg), ETA_RANGE))
        out["mass_eta_hist"] = [[float(v) for v in row] for row in h2]
    return out


def va_round(*, seed: int, noise_model: str, particles: int, kernel: str) -> dict[str, Any]:
    flight = simulated_flight(VA_NOISE, 1.0)
    return filter_round(flight, seed=seed, noise_model=noise_model, particles=particles,
                        kernel=kernel, histograms=True, thrust_error=SIM_THRUST_ERROR)


def table_v_round(*, seed: int, noise_model: str, particles: int, kernel: str
                  ) -> dict[str, Any]:
    flight = simulated_flight("n1", TABLE_V_SIM_SCALE)
    return filter_round(flight, seed=seed, noise_model=noise_model, particles=particles,
                        kernel=kernel, thrust_error=SIM_THRUST_ERROR)


def real_round(*, seed: int, path: str, particles: int, kernel: str) -> dict[str, Any]:
    return filter_round(_real_flight(path), seed=seed, noise_model="auto", particles=particles,
                        kernel=kernel)


def mass_rounds(sizes: dict[str, int], particles: int, kernel: str,
                real_paths: list[Path]) -> list[Round]:
    """Every round of the mass report, in report order."""
    common = {"particles": particles, "kernel": kernel}
    rounds = [Round("va", m, i, va_round, {"noise_model": m, **common})
              for m in MODELS for i in range(sizes["va"])]
    rounds += [Round("table_v", m, i, table_v_round, {"noise_model": m, **common})
               for m in MODELS for i in range(sizes["table_v"])]
    rounds += [Round("real", p.stem, i, real_round, {"path": str(p.resolve()), **common})
               for p in real_paths for i in range(sizes["real"])]
    return rounds


def ridge_profiles(n_eta: int = 7, n_mass: int = 7, duration_s: int = 120) -> dict[str, Any]:
    """VII.A, Fig. 9: noise-free climbs varying η at mid mass and mass at η 0.9."""
    perf = performance(VA_TYPE)
    mid = (perf.oew_kg + perf.mtow_kg) / 2

    def track(mass: float, eta: float) -> dict[str, list[float]] | None:
        try:
            f = simulate_climb(VA_TYPE, mass, eta, noise="n1", seed=0,
                               duration_s=duration_s, noise_scale=0.0)
        except ValueError:  # η below eq. 27's minimum at this mass
            return None
        x = np.radians(f["latitude"].to_numpy() - f["latitude"].iloc[0]) * 6_371_000.0
        y = (np.radians(f["longitude"].to_numpy() - f["longitude"].iloc[0]) * 6_371_000.0
             * np.cos(np.radians(f["latitude"].iloc[0])))
        return {"t_s": (f["timestamp"] - f["timestamp"].iloc[0]).tolist(),
                "distance_m": np.hypot(x, y).tolist(), "tas_kt": f["tas"].tolist()}

    by_eta = {f"{e:.3f}": track(mid, e) for e in np.linspace(0.85, 1.0, n_eta)}
    by_mass = {f"{m:.0f}": track(m, 0.9) for m in np.linspace(perf.oew_kg, perf.mtow_kg, n_mass)}
    return {"mass_fixed_kg": mid, "eta_fixed": 0.9,
            "by_eta": {k: v for k, v in by_eta.items() if v is not None},
            "by_mass": {k: v for k, v in by_mass.items() if v is not None}}


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-experiment numbers for the report from the round records."""
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for rec in records:
        by.setdefault((rec["experiment"], rec["model"]), []).append(rec["result"])
    out: dict[str, Any] = {"va": {}, "table_v": {}, "real": {}}
    for (exp, model), res in sorted(by.items()):
        m = np.array([r["mass_kg"] for r in res])
        sm = np.array([r["mass_std_kg"] for r in res])
        eta = np.array([r["eta"] for r in res])
        se = np.array([r["eta_std"] for r in res])
        conv = [r["converged_after_s"] for r in res]
        mtow = res[0]["mtow_kg"]
        row: dict[str, Any] = {
            "rounds": len(res), "mass_mean_kg": float(m.mean()),
            "mass_spread_kg": float(m.std(ddof=1)) if len(m) > 1 else 0.0,
            "two_sigma_m_kg": float(2 * sm.mean()),
            "two_sigma_m_se_kg": float(2 * sm.std(ddof=1) / np.sqrt(len(sm)))
            if len(sm) > 1 else 0.0,
            "two_sigma_m_pct_mtow": float(200 * sm.mean() / mtow),
            "eta_mean": float(eta.mean()), "two_sigma_eta": float(2 * se.mean()),
            "converged": int(sum(c is not None for c in conv)),
            "converged_after_s_median": (float(np.median([c for c in conv if c is not None]))
                                         if any(c is not None for c in conv) else None)}
        truth = res[0]["truth_mass_kg"]
        if truth:
            err = 100 * (m - truth) / truth
            row.update(truth_mass_kg=float(truth), error_pct_mean=float(err.mean()),
                       abs_error_pct=[float(abs(e)) for e in err],
                       covered_2sigma=int(np.sum(np.abs(m - truth) <= 2 * sm)))
        out[exp][model] = row
    real_errs = [e for row in out["real"].values() for e in row.get("abs_error_pct", [])]
    if real_errs:
        out["real_all"] = {"mae_pct": float(np.mean(real_errs)),
                           "median_pct": float(np.median(real_errs)), "runs": len(real_errs)}
    return out
