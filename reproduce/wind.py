"""In 't Veld et al., section IV.B (and Fig. 12, 13), as independent rounds.

IV.B: the flight file's wind reports are taken as the truth; N(0, 1.5 m/s) noise is added
(chosen here: to each of the east and north components, so the speed noise is about 1.5 m/s
and the direction gets the matching angular noise); the filter runs on the noisy reports and
its speed profile is compared with the true reports. A round is one noise draw. Two errors per
report, at its altitude: *filtered*, the posterior of the report's own second (what the paper's
Fig. 13 shows), and *predicted*, the posterior of the second before (strictly before the
report). The RMS of each round comes with a bootstrap mean and spread over the reports
(``BOOTSTRAP`` resamples), as in the paper's Fig. 13(b), beside the RMS of the noise itself.

The leave-aircraft-out table (``core.wind.evaluation.holdout``): one split per round.
Fig. 12: innovation e, gain K and P of the bin with the most reports, over time (one run).
Fig. 13: the profile at the time of most reports with its ±2σ band, the true and noisy reports
of the surrounding minute.

A simulated file with its known profile beside it (``*_wind_truth.csv``) is also scored against
that profile: the reports themselves then carry the simulator's noise, which the paper's 'truth'
(real reports) carries too but could not show.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

import numpy as np

from core import Flight, load_flight
from core.wind import (
    WindObservations,
    WindSettings,
    WindTruthTable,
    estimate_wind,
    ground_station,
    holdout,
    speed_direction_from_uv,
    truth_beside,
    wind_observations,
)
from reproduce.runner import Round

NOISE_MS = 1.5  # IV.B: "std: 1.5 m/s (3 kts, representing the average FMS noise)"
PAPER_RMS_MS = 0.67  # IV.B, Fig. 13(b)
BOOTSTRAP = 1000
HOLDOUT_SHARE = 0.2
CONFIGS = {"defaults": WindSettings(), "true R": WindSettings(r_alt=NOISE_MS**2)}


@functools.lru_cache(maxsize=4)
def _flight(path: str) -> Flight:
    return load_flight(Path(path))


@functools.lru_cache(maxsize=4)
def _observations(path: str) -> WindObservations:
    return wind_observations(_flight(path))


@functools.lru_cache(maxsize=4)
def _truth_table(path: str) -> WindTruthTable | None:
    return truth_beside(path)


def _profile_speed(table: WindTruthTable, t: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The known profile's speed at each report's time and altitude (linear in altitude)."""
    out = np.empty(len(t))
    i = np.clip(np.searchsorted(table.t, t, side="right") - 1, 0, len(table.t) - 1)
    for j in np.unique(i):
        sel = i == j
        out[sel] = np.interp(h[sel], table.alt_ft, table.speed_ms[j])
    return out


def noisy(obs: WindObservations, rng: np.random.Generator) -> WindObservations:
    """The reports with N(0, NOISE_MS) added to each wind component."""
    u = obs.u_ms + NOISE_MS * rng.standard_normal(len(obs))
    v = obs.v_ms + NOISE_MS * rng.standard_normal(len(obs))
    s, d = speed_direction_from_uv(u, v)
    return dataclasses.replace(obs, u_ms=u, v_ms=v, speed_ms=s, direction_deg=d)


def _bootstrap_rms(err: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    sq = err**2
    idx = rng.integers(0, len(sq), size=(BOOTSTRAP, len(sq)))
    rms = np.sqrt(sq[idx].mean(axis=1))
    return float(rms.mean()), float(rms.std(ddof=1))


def _speed_at(est: Any, t: np.ndarray, h: np.ndarray) -> np.ndarray:
    """The speed filter's value at each (time, altitude): the posterior of that second."""
    k = np.maximum(np.floor(t - est.t0), 0).astype(np.int64)
    uniq, inv = np.unique(k, return_inverse=True)
    prof = est.at_seconds(uniq)
    i, w = est.bins.weights(h)
    rows = prof.speed_ms[inv]
    n = np.arange(len(t))
    return np.asarray(rows[n, i] * (1.0 - w) + rows[n, i + 1] * w)


def noise_round(*, seed: int, path: str, config: str) -> dict[str, Any]:
    """One noise draw: the filter on noisy reports against the true ones (module docstring)."""
    flight, truth = _flight(path), _observations(path)
    settings = CONFIGS[config]
    rng = np.random.default_rng(seed)
    obs = noisy(truth, rng)
    own = ground_station(flight)
    est = estimate_wind(flight, settings, own, observations=obs)
    used = settings.bins.contains(truth.alt_ft) & (
        own.distance_nm(truth.east_m, truth.north_m) <= settings.max_distance_nm)
    used &= np.floor(truth.t - est.t0) >= 1
    t, h, s_true = truth.t[used], truth.alt_ft[used], truth.speed_ms[used]
    filtered = _speed_at(est, t, h) - s_true
    predicted = _speed_at(est, t - 1.0, h) - s_true
    measured = obs.speed_ms[used] - s_true
    errors = [("filtered", filtered), ("predicted", predicted), ("noise", measured)]
    table = _truth_table(path)
    if table is not None:  # a simulated file: also against the profile the reports came from
        known = _profile_speed(table, t, h)
        errors += [("filtered_vs_profile", filtered + s_true - known),
                   ("reports_vs_profile", s_true - known)]
    out: dict[str, Any] = {"reports": int(used.sum())}
    for name, err in errors:
        mean, spread = _bootstrap_rms(err, rng)
        out[name] = {"rms_ms": float(np.sqrt(np.mean(err**2))), "bootstrap_mean_ms": mean,
                     "bootstrap_std_ms": spread}
    return out


def holdout_round(*, seed: int, path: str) -> dict[str, Any]:
    """One leave-aircraft-out split with the default settings."""
    r = holdout(_flight(path), WindSettings(), fraction=HOLDOUT_SHARE, seed=seed)
    return {"reports": r.n_reports, "train_aircraft": r.n_train_aircraft,
            "test_aircraft": r.n_test_aircraft, "rms": r.rms}


def wind_rounds(path: Path, sizes: dict[str, int]) -> list[Round]:
    p = str(path.resolve())
    rounds = [Round("noise", cfg.replace(" ", "_"), i, noise_round, {"path": p, "config": cfg})
              for cfg in CONFIGS for i in range(sizes["noise"])]
    rounds += [Round("holdout", "defaults", i, holdout_round, {"path": p})
               for i in range(sizes["holdout"])]
    return rounds


def traces(path: Path) -> dict[str, Any]:
    """Fig. 12 and Fig. 13 from one run on one noise draw (seed 0) with the default settings."""
    flight, truth = _flight(str(path.resolve())), _observations(str(path.resolve()))
    obs = noisy(truth, np.random.default_rng(0))
    settings = CONFIGS["defaults"]
    est = estimate_wind(flight, settings, ground_station(flight), observations=obs)
    run = est.runs["speed"] if "speed" in est.runs else est.runs["east"]
    bins = est.bins
    i, w = bins.weights(est.observations.alt_ft)
    counts = np.bincount(np.where(w < 0.5, i, i + 1), minlength=bins.n)
    b = int(np.argmax(counts))
    k_steps = run.k_steps
    step = max(1, len(k_steps) // 600)  # at most ~600 points per trace
    t_min, e_b, k_b, p_b = [], [], [], []
    for s, snap in enumerate(run.update_snapshots()):  # one pass, not a replay per step
        if s % step:
            continue
        near = np.abs(snap.alt_ft - bins.altitude_ft[b]) <= settings.bin_ft
        t_min.append((snap.t - est.t0) / 60.0)
        p_b.append(float(snap.P[b, b]))
        if near.any():
            j = int(np.flatnonzero(near)[np.argmax(np.abs(snap.K[b, near]))])
            e_b.append(float(snap.e[j]))
            k_b.append(float(snap.K[b, j]))
        else:
            e_b.append(float("nan"))
            k_b.append(float("nan"))
    # Fig. 13: the second with the most reports in the minute around it
    k_obs = np.floor(est.observations.t - est.t0).astype(np.int64)
    per_min = np.bincount(k_obs // 60)
    k13 = int(np.argmax(per_min)) * 60 + 59
    prof = est.at_seconds([min(k13, est.n_steps - 1)])
    win = np.abs(truth.t - (est.t0 + k13)) <= 60.0
    return {
        "bin_ft": float(bins.altitude_ft[b]), "t_min": t_min, "e": e_b, "K": k_b, "P": p_b,
        "profile_t_min": k13 / 60.0, "altitude_ft": bins.altitude_ft.tolist(),
        "speed_ms": prof.speed_ms[0].tolist(),
        "speed_2sigma_ms": (2 * np.sqrt(prof.speed_var[0])).tolist(),
        "true_alt_ft": truth.alt_ft[win].tolist(), "true_speed_ms": truth.speed_ms[win].tolist(),
        "noisy_speed_ms": obs.speed_ms[win].tolist(),
    }


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {"noise": {}, "holdout": {}}
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for rec in records:
        by.setdefault((rec["experiment"], rec["model"]), []).append(rec["result"])
    for (exp, model), res in sorted(by.items()):
        if exp == "noise":
            out["noise"][model] = {
                name: {"rms_ms_mean": float(np.mean([r[name]["rms_ms"] for r in res])),
                       "rms_ms_spread": float(np.std([r[name]["rms_ms"] for r in res], ddof=1))
                       if len(res) > 1 else 0.0,
                       "bootstrap_std_ms": float(np.mean([r[name]["bootstrap_std_ms"]
                                                          for r in res]))}
                for name in res[0] if name != "reports"} | {"rounds": len(res)}
        else:
            methods = res[0]["rms"].keys()
            out["holdout"] = {
                m: {q: float(np.mean([r["rms"][m][q] for r in res]))
                    for q in ("speed", "direction", "vector")} for m in methods}
            out["holdout_splits"] = len(res)
    return out
