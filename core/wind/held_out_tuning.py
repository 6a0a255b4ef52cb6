"""Noise settings that predict aircraft the profile has not seen: the leave-aircraft-out score,
minimised directly.

The innovation likelihood (:mod:`core.wind.tuning`) is the right criterion only for a model
that describes the errors. Mode-S-derived winds carry errors that last for an aircraft's track,
and on them the likelihood's best settings predict other aircraft worse than the defaults
(docs/models/wind.md). This fit asks the question a user of the profile asks instead: how well
does the profile built from some aircraft predict the reports of the others?

Objective: the aircraft in :data:`FOLDS` groups (seed :data:`FIT_SEED`, other groups than the
check's in :mod:`core.wind.tuning_check`); each group is left out once, the filter runs on the
others' reports, and each left-out report in the area is predicted from the previous second's
profile at its altitude (as :func:`core.wind.evaluation.held_out` does). The objective is the
vector RMS pooled over all left-out reports.

The filter's estimate depends on its variances only through their ratios (P0 aside, which
the first reports overwhelm), so the score cannot tell R_alt 25, Q 0.001 from R_alt 250, Q 0.01.
The fit therefore

1. moves R_alt, with Q and α fixed at the given values: one line through the settings that
   sets both the weight of a report against the profile's drift (R/Q) and how much of R comes
   from the report's distance (α·d against R_alt). Nelder–Mead (``scipy.optimize.minimize``)
   over log10 R_alt, from the given value, a first step of :data:`FIRST_STEP` decades, at most
   :data:`MAX_RUNS` objective runs (each is ``FOLDS`` filter runs), within
   :data:`SEARCH_R_ALT`; the score is not smooth (a report enters or leaves a bin's mean), so
   no gradient is used. On ten splits of the Schiphol hour this line predicted the held-out
   aircraft better than moving Q alone (the distance's share fixed) and than moving R_alt and
   α together, which fitted the training aircraft better and the held-out ones worse
   (docs/models/wind.md);
2. then scales R_alt, α, Q and P0 by one factor, the mean over the left-out reports of
   |e|² / (σ²ᵤ + σ²ᵥ + 2R): the squared error of each prediction over its predicted variance
   (the profile's, eq. 13's CPCᵀ, plus the report's R of eq. 10). The gain, and so the
   profile, stays the same, and its ±2σ then covers the left-out reports as often as it claims
   on average.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.flight import Flight
from core.wind.estimate import WindSettings, estimate_wind
from core.wind.evaluation import predictive_variance
from core.wind.observations import WindObservations
from core.wind.own_track import OwnTrack, ground_station
from core.wind.tuning import BOUNDS, Progress

FOLDS = 4
FIT_SEED = 1
MAX_RUNS = 48
FIRST_STEP = 0.5  # decades
SEARCH_R_ALT = (1e-2, 1e4)  # (m/s)², the command line's range: step 2 scales it back
MIN_AIRCRAFT = 5


def held_out_bounds() -> dict[str, tuple[float, float]]:
    """The fit's ranges: R_alt's search (step 1), and the bounds that step 2's common scale of
    R_alt, α and Q is clipped to."""
    return {"r_alt": (SEARCH_R_ALT[0], max(SEARCH_R_ALT[1], BOUNDS["r_alt"][1])),
            "alpha": BOUNDS["alpha"], "q": BOUNDS["q"]}


def aircraft_groups(obs: WindObservations, k: int, seed: int) -> list[set[str]]:
    """The aircraft in ``k`` groups of about equal size (shuffled with ``seed``)."""
    aircraft = np.array(sorted(set(obs.icao24)), dtype=object)
    order = np.random.default_rng(seed).permutation(len(aircraft))
    return [set(aircraft[order[i::k]]) for i in range(min(k, len(aircraft)))]


@dataclass(frozen=True)
class _Fold:
    train: WindObservations
    train_d_nm: NDArray[np.float64]  # the training reports' distance to the own track
    aircraft: NDArray[np.object_]  # icao24 of the left-out reports the fold predicts
    t: NDArray[np.float64]
    alt_ft: NDArray[np.float64]
    d_nm: NDArray[np.float64]  # their distance to the own track
    u_ms: NDArray[np.float64]
    v_ms: NDArray[np.float64]


@dataclass(frozen=True)
class Prediction:
    """The left-out reports predicted under one set of settings."""

    rms: float  # vector RMS, m/s (NaN when nothing was predicted)
    spread: float  # mean |e|² / (σ²ᵤ + σ²ᵥ + 2R): 1 when the claimed variance fits
    n: int


class LeaveOutScore:
    """The objective of the module docstring for one file (bins and area of ``settings``)."""

    def __init__(self, flight: Flight, obs: WindObservations, settings: WindSettings,
                 own: OwnTrack | None = None, folds: int = FOLDS, seed: int = FIT_SEED) -> None:
        self.flight, self.own = flight, own or ground_station(flight)
        d = self.own.distance_nm(obs.east_m, obs.north_m)
        inside = settings.bins.contains(obs.alt_ft) & (d <= settings.max_distance_nm)
        self.folds: list[_Fold] = []
        t_first = float(np.floor(obs.t.min())) if len(obs) else 0.0
        for group in aircraft_groups(obs, folds, seed):
            out = np.array([a in group for a in obs.icao24], dtype=bool)
            test = out & inside & (obs.t - t_first >= 1.0)
            if not test.any() or out.all():
                continue
            self.folds.append(_Fold(obs.subset(~out), d[~out], obs.icao24[test], obs.t[test],
                                    obs.alt_ft[test], d[test], obs.u_ms[test], obs.v_ms[test]))
        self.runs = 0

    @property
    def n_reports(self) -> int:
        return sum(len(f.t) for f in self.folds)

    def predict(self, settings: WindSettings) -> Prediction:
        """Each fold's left-out reports predicted by the others' profile of the second before."""
        sq, ratio, n = 0.0, 0.0, 0
        for fold in self.folds:
            self.runs += 1
            try:
                est = estimate_wind(self.flight, settings, self.own, observations=fold.train,
                                    d_nm=fold.train_d_nm)
            except ValueError:  # no training report in the area: this fold predicts nothing
                continue
            keep = fold.t - est.t0 >= 1.0
            u, v, var_u, var_v = est.vector_at(fold.t[keep] - 1.0, fold.alt_ft[keep])
            e2 = (u - fold.u_ms[keep]) ** 2 + (v - fold.v_ms[keep]) ** 2
            sq += float(np.sum(e2))
            ratio += float(np.sum(e2 / predictive_variance(settings, var_u, var_v,
                                                           fold.d_nm[keep])))
            n += int(keep.sum())
        if n == 0:
            return Prediction(math.nan, math.nan, 0)
        return Prediction(math.sqrt(sq / n), ratio / n, n)

    def __call__(self, settings: WindSettings) -> float:
        """Vector RMS (m/s) of the left-out reports predicted by the others' profile."""
        return self.predict(settings).rms


@dataclass(frozen=True)
class ScoreFit:
    settings: WindSettings  # the fitted settings (the given ones when ``ok`` is False)
    names: tuple[str, ...]
    start_rms: float  # the objective at the given settings, m/s
    rms: float  # at the fitted ones
    scale: float  # step 2's factor
    runs: int  # filter runs
    seconds: float
    ok: bool
    message: str


def fit_score(score: LeaveOutScore, start: WindSettings, progress: Progress | None = None,
              max_runs: int = MAX_RUNS) -> ScoreFit:
    """The settings of least leave-aircraft-out RMS, their variance calibrated (the module
    docstring)."""
    from scipy.optimize import minimize  # only here: a third of a second of every start

    clock = time.perf_counter()
    fitted = ("r_alt", "alpha", "q")
    if len(score.folds) < 2:
        return ScoreFit(start, fitted, math.nan, math.nan, 1.0, 0, 0.0, False,
                        "too few aircraft with reports in the area to leave some out: keeping "
                        "the given settings")
    lo, hi = np.log10(SEARCH_R_ALT)
    z0 = float(np.clip(np.log10(start.r_alt), lo, hi))  # step 1 moves log10 R_alt alone
    calls = [0]

    def settings_at(z: NDArray[np.float64]) -> WindSettings:
        return replace(start, r_alt=float(10.0 ** np.clip(z[0], lo, hi)))

    def objective(z: NDArray[np.float64]) -> float:
        calls[0] += 1
        if progress is not None:
            progress(min(calls[0], max_runs), max_runs)
        f = score(settings_at(z))
        return f if math.isfinite(f) else 1e9

    f0 = objective(np.array([z0]))
    if not math.isfinite(f0) or f0 >= 1e9:
        return ScoreFit(start, fitted, math.nan, math.nan, 1.0, score.runs,
                        time.perf_counter() - clock, False,
                        "no left-out report could be predicted: keeping the given settings")
    step = FIRST_STEP if z0 + FIRST_STEP <= hi else -FIRST_STEP
    res = minimize(objective, np.array([z0]), method="Nelder-Mead",
                   options={"maxfev": max_runs - 2, "initial_simplex": [[z0], [z0 + step]],
                            "xatol": 0.02, "fatol": 1e-3})
    best = settings_at(res.x)
    scale = score.predict(best).spread
    chosen = best
    if math.isfinite(scale) and scale > 0:
        scaled: dict[str, Any] = {n: float(np.clip(getattr(best, n) * scale, *BOUNDS[n]))
                                  for n in ("r_alt", "alpha", "q")}
        chosen = replace(best, **scaled, p0=best.p0 * scale)
    f = score(chosen)
    if not f <= float(res.fun) + 1e-6:  # a variance clipped at a bound moved the profile
        chosen, f, scale = best, float(res.fun), 1.0
    seconds = time.perf_counter() - clock
    if not f < f0:
        return ScoreFit(start, fitted, f0, f0, 1.0, score.runs, seconds, False,
                        "no setting tried predicts the left-out aircraft better than the given "
                        "ones: keeping them")
    return ScoreFit(chosen, fitted, f0, f, scale, score.runs, seconds, True,
                    f"leave-aircraft-out RMS {f0:.2f} -> {f:.2f} m/s over {score.n_reports} "
                    f"reports ({len(score.folds)} groups of aircraft, each left out once; "
                    f"variances scaled by {scale:.3g} to the left-out errors)")
