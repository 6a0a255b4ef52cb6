"""Noise settings from the data: maximise the innovation log-likelihood.

``--tune-wind`` and *Tune from data* fit this way (with the per-aircraft bias on) for reported
winds, minimise the leave-aircraft-out score for Mode-S-derived ones, and keep the fit only when
it predicts aircraft left out of the profile better (:mod:`core.wind.tuning_check`).

For a linear-Gaussian state-space model the innovations e(k) ~ N(0, S(k)) are independent, so
Σₖ log N(e(k); 0, S(k)) (:mod:`core.wind.consistency`) is the exact log-likelihood of all reports
given the noise settings, the standard way to fit Q and R (prediction-error / maximum-likelihood
identification). Fitted here, in log10 of each (the variances span decades):

====================== =================== ======================================================
setting                bounds              when
====================== =================== ======================================================
``r_alt`` (m/s)²       0.01 – 1000         always
``q`` (m/s)²/s         1e-7 – 1            always
``alpha`` (m/s)²/NM    1e-4 – 100          when the reports' distances spread over >= 2 NM
``direction_scale``    1 – 2000            speed/direction variant (direction variances / speed's)
``bias_var`` (m/s)²    0.01 – 400          when the per-aircraft bias is on
``bias_tau_s`` s       10 – 36000          when the per-aircraft bias is on
====================== =================== ======================================================

Optimiser: ``scipy.optimize.minimize(method="L-BFGS-B")`` from the given settings (clipped into
the bounds), forward-difference gradients (step 1e-4 in log10), at most
:data:`MAX_EVALUATIONS` likelihood runs. Each run is one likelihood-only filter pass
(``JointRun(keep=False)``, no states stored). P0, the bins and the area are not fitted: they
choose which data and which start, not the noise.

When there is too little to fit (fewer than :data:`MIN_REPORTS` reports or :data:`MIN_SECONDS`
seconds with data) or the optimiser does not converge, the result says so in one line and keeps
the given settings.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core.flight import Flight
from core.wind.estimate import WindSettings, run_filters, select_observations
from core.wind.observations import WindObservations
from core.wind.own_track import OwnTrack, ground_station

BOUNDS: dict[str, tuple[float, float]] = {
    "r_alt": (1e-2, 1e3),
    "q": (1e-7, 1.0),
    "alpha": (1e-4, 1e2),
    "direction_scale": (1.0, 2e3),
    "bias_var": (1e-2, 4e2),
    "bias_tau_s": (10.0, 3.6e4),
}
UNITS = {"r_alt": "(m/s)²", "q": "(m/s)²/s", "alpha": "(m/s)²/NM", "direction_scale": "deg²/(m/s)²",
         "bias_var": "(m/s)²", "bias_tau_s": "s"}
# what a fit maximises or minimises: the innovation likelihood (this module) or the
# leave-aircraft-out score (core.wind.held_out_tuning); "auto" chooses by the kind of report
OBJECTIVES = ("likelihood", "held-out")
METHODS = {"likelihood": "L-BFGS-B on log10 of each setting, innovation log-likelihood",
           "held-out": "Nelder-Mead on log10 R_alt (Q, alpha fixed), leave-aircraft-out vector "
                       "RMS, then all variances scaled to the left-out errors"}
MIN_REPORTS = 60
MIN_SECONDS = 30
MIN_DISTANCE_SPREAD_NM = 2.0
MAX_EVALUATIONS = 300
FD_STEP = 1e-4  # log10 units
# where a fit starts the per-aircraft bias when it is off: (m/s)² and s, a few m/s lasting
# minutes (heading and airspeed offsets of Mode-S winds, core.wind.aircraft_bias)
BIAS_START = (4.0, 600.0)

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class TuneData:
    """The selected reports of a file, ready for many likelihood runs."""

    obs: WindObservations
    d_nm: NDArray[np.float64]

    @classmethod
    def from_flight(cls, flight: Flight, settings: WindSettings, own: OwnTrack | None = None,
                    observations: WindObservations | None = None,
                    d_nm: NDArray[np.float64] | None = None) -> TuneData:
        """Raises ValueError when the file has no usable report in the area."""
        own = own or ground_station(flight)
        obs, d, _ = select_observations(flight, settings, own, observations, d_nm)
        return cls(obs, d)

    @property
    def n_seconds(self) -> int:
        return len(np.unique(np.floor(self.obs.t)))

    @property
    def too_few(self) -> bool:
        """Fewer than :data:`MIN_REPORTS` reports or :data:`MIN_SECONDS` seconds with data."""
        return len(self.obs) < MIN_REPORTS or self.n_seconds < MIN_SECONDS

    def log_likelihood(self, settings: WindSettings) -> float:
        """Σ log N(e; 0, S) of both filters under ``settings`` (same bins and area)."""
        joint, _ = run_filters(settings, self.obs, self.d_nm, keep=False)
        return float(joint.log_lik.sum())

    def parameters(self, settings: WindSettings) -> list[str]:
        """The settings a fit can identify from these data (see the module docstring)."""
        names = ["r_alt", "q"]
        if np.ptp(self.d_nm) >= MIN_DISTANCE_SPREAD_NM:
            names.append("alpha")
        if settings.variant == "speed_direction":
            names.append("direction_scale")
        if settings.bias_var > 0:
            names += ["bias_var", "bias_tau_s"]
        return names


@dataclass(frozen=True)
class HeldOutCheck:
    """Vector RMS (m/s) on the reports of aircraft held out of the fit: the filter with the
    given and with the fitted settings, and the baselines (``core.wind.tuning_check``)."""

    given: float
    tuned: float
    baselines: dict[str, float]
    n_reports: int
    n_aircraft: int  # each held out once
    fitted: dict[str, float]  # the fit's values, kept or not
    # of those reports, inside the filter's predictive 95 % circle (core.wind.evaluation)
    given_inside: float = float("nan")
    tuned_inside: float = float("nan")

    @property
    def better(self) -> bool:
        return self.tuned < self.given

    def line(self) -> str:
        rest = ", ".join(f"{name} {v:.2f}" for name, v in self.baselines.items())
        return (f"vector RMS on aircraft left out of the profile ({self.n_reports} reports, each "
                f"of {self.n_aircraft} aircraft left out once): fitted {self.tuned:.2f} m/s, "
                f"given {self.given:.2f}; {rest}; inside the 95 % circle: fitted "
                f"{100 * self.tuned_inside:.0f} %, given {100 * self.given_inside:.0f} %")

    def to_json(self) -> dict[str, object]:
        return {"given": round(self.given, 4), "tuned": round(self.tuned, 4),
                "baselines": {k: round(v, 4) for k, v in self.baselines.items()},
                "reports": self.n_reports, "aircraft": self.n_aircraft,
                "fitted": self.fitted, "given_inside_95": round(self.given_inside, 4),
                "tuned_inside_95": round(self.tuned_inside, 4)}


@dataclass(frozen=True)
class TuneResult:
    settings: WindSettings  # the chosen settings, or the given ones when the fit failed
    start: WindSettings
    fitted: tuple[str, ...]
    ok: bool
    message: str  # one line
    log_likelihood: float
    start_log_likelihood: float
    n_evaluations: int
    seconds: float
    check: HeldOutCheck | None = None  # the fit scored on aircraft it did not see
    objective: str = "likelihood"  # or "held-out" (core.wind.held_out_tuning)
    bounds: dict[str, tuple[float, float]] | None = None  # the fit's ranges; None: BOUNDS

    def what(self) -> str:
        """What the fit changed, one clause (for the CLI and the tab)."""
        if self.objective == "held-out":
            return f"{self.message} ({self.n_evaluations} filter runs, {self.seconds:.1f} s)"
        return (f"log-likelihood {self.start_log_likelihood:.1f} -> {self.log_likelihood:.1f} "
                f"({self.n_evaluations} filter runs, {self.seconds:.1f} s; {self.message})")

    def lines(self) -> list[str]:
        check = [f"  {self.check.line()}"] if self.check is not None else []
        if not self.ok:
            unapplied = self.unapplied_values()
            if unapplied:
                check.insert(0, f"  the fit, not applied: {unapplied}")
            return [f"wind tuning: {self.message}", *check]
        chosen = self._values({name: getattr(self.settings, name) for name in self.fitted})
        return [f"wind tuning ({self.objective}): {chosen}", f"  {self.what()}", *check]

    def _values(self, values: dict[str, float]) -> str:
        """``r_alt 3.665 (m/s)², …`` of the fitted settings among ``values``."""
        return ", ".join(f"{name} {values[name]:.4g} {UNITS[name]}" for name in self.fitted
                         if name in values)

    def unapplied_values(self) -> str:
        """The values of a fit made and then not applied (its check found it worse), as
        ``r_alt 3.665 (m/s)², …``; "" when it was applied or never made."""
        if self.ok or self.check is None:
            return ""
        return self._values(self.check.fitted)

    def to_json(self) -> dict[str, object]:
        return {
            "ok": self.ok, "message": self.message, "fitted": list(self.fitted),
            "objective": self.objective,
            "method": METHODS[self.objective],
            "bounds": {name: list((self.bounds or BOUNDS)[name]) for name in self.fitted},
            "log_likelihood": round(self.log_likelihood, 4),
            "start_log_likelihood": round(self.start_log_likelihood, 4),
            "start": {name: getattr(self.start, name) for name in self.fitted},
            "evaluations": self.n_evaluations, "seconds": round(self.seconds, 3),
            "held_out": self.check.to_json() if self.check is not None else None,
        }


def _with(settings: WindSettings, names: list[str], z: NDArray[np.float64]) -> WindSettings:
    values: dict[str, Any] = {name: float(10.0**v) for name, v in zip(names, z, strict=True)}
    return replace(settings, **values)


def with_bias(settings: WindSettings) -> WindSettings:
    """``settings`` with the per-aircraft bias on (from :data:`BIAS_START` when it is off): the
    model a fit needs for Mode-S winds, whose errors last a whole track."""
    if settings.bias_var > 0:
        return settings
    return replace(settings, bias_var=BIAS_START[0], bias_tau_s=BIAS_START[1])


def tune_wind(data: TuneData, start: WindSettings, progress: Progress | None = None,
              max_evaluations: int = MAX_EVALUATIONS) -> TuneResult:
    """The settings of highest innovation log-likelihood (see the module docstring)."""
    from scipy.optimize import minimize  # only here: a third of a second of every start

    clock = time.perf_counter()
    names = data.parameters(start)
    m, k = len(data.obs), data.n_seconds
    if data.too_few:
        ll = data.log_likelihood(start) if m else math.nan
        return TuneResult(start, start, tuple(names), False,
                          f"too few reports to tune ({m} reports in {k} s within the profile's "
                          f"area; {MIN_REPORTS} in {MIN_SECONDS} s needed): keeping the given "
                          f"settings", ll, ll, 1 if m else 0, time.perf_counter() - clock)
    lo = np.log10([BOUNDS[n][0] for n in names])
    hi = np.log10([BOUNDS[n][1] for n in names])
    z0 = np.clip(np.log10([max(getattr(start, n), 1e-300) for n in names]), lo, hi)
    count = [0]
    penalty = [math.inf]

    def objective(z: NDArray[np.float64]) -> float:
        count[0] += 1
        if progress is not None:
            progress(min(count[0], max_evaluations), max_evaluations)
        try:
            ll = data.log_likelihood(_with(start, names, z))
        except (np.linalg.LinAlgError, ValueError, FloatingPointError):
            return penalty[0]
        if not math.isfinite(ll):
            return penalty[0]
        return -ll / m

    f0 = objective(z0)
    start_ll = data.log_likelihood(start)
    if not math.isfinite(f0):
        return TuneResult(start, start, tuple(names), False,
                          "the likelihood of the given settings cannot be computed: keeping them",
                          start_ll, start_ll, count[0], time.perf_counter() - clock)
    penalty[0] = f0 + 1e3  # finite, far worse than the start: L-BFGS-B steps back
    res = minimize(objective, z0, method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True)),
                   options={"maxfun": max_evaluations, "eps": FD_STEP, "ftol": 1e-6,
                            "gtol": 1e-5})
    z = np.clip(res.x, lo, hi)
    chosen = _with(start, names, z)
    ll = -float(res.fun) * m
    seconds = time.perf_counter() - clock
    converged = bool(res.success) or ("ABNORMAL" in str(res.message).upper() and (
        np.max(np.abs(res.jac)) < 1e-3))
    if not converged or not math.isfinite(ll) or ll < start_ll:
        return TuneResult(start, start, tuple(names), False,
                          f"the fit did not converge ({res.message}; {count[0]} filter runs): "
                          f"keeping the given settings", start_ll, start_ll, count[0], seconds)
    at_bound = [n for n, v, a, b in zip(names, z, lo, hi, strict=True)
                if min(v - a, b - v) < 1e-3]
    note = "converged" + (f"; at a bound: {', '.join(at_bound)}" if at_bound else "")
    return TuneResult(chosen, start, tuple(names), True, note, ll, start_ll, count[0], seconds)


@dataclass(frozen=True)
class LikelihoodSurface:
    """Log-likelihood over a grid of two settings, the others fixed (the app draws it)."""

    x_name: str
    x: NDArray[np.float64]
    y_name: str
    y: NDArray[np.float64]
    log_lik: NDArray[np.float64]  # (len(y), len(x)), NaN where the run failed

    @property
    def best(self) -> tuple[float, float]:
        j, i = np.unravel_index(np.nanargmax(self.log_lik), self.log_lik.shape)
        return float(self.x[i]), float(self.y[j])


def likelihood_surface(data: TuneData, settings: WindSettings, x_name: str = "r_alt",
                       x_values: NDArray[np.float64] | None = None, y_name: str = "q",
                       y_values: NDArray[np.float64] | None = None, points: int = 9,
                       span: float = 30.0, progress: Progress | None = None) -> LikelihoodSurface:
    """Σ log N(e; 0, S) at every (x, y); by default ``points`` log-spaced values from
    setting/span to setting·span (within the bounds) for each axis."""
    def axis(name: str, values: NDArray[np.float64] | None) -> NDArray[np.float64]:
        if values is not None:
            return np.asarray(values, dtype=float)
        lo, hi = BOUNDS[name]
        c = getattr(settings, name)
        c = c if c > 0 else lo
        return np.logspace(np.log10(max(c / span, lo)), np.log10(min(c * span, hi)), points)

    xs, ys = axis(x_name, x_values), axis(y_name, y_values)
    out = np.full((len(ys), len(xs)), np.nan)
    total = out.size
    for j, yv in enumerate(ys):
        for i, xv in enumerate(xs):
            try:
                values: dict[str, Any] = {x_name: float(xv), y_name: float(yv)}
                out[j, i] = data.log_likelihood(replace(settings, **values))
            except (np.linalg.LinAlgError, ValueError):
                pass
            if progress is not None:
                progress(j * len(xs) + i + 1, total)
    return LikelihoodSurface(x_name, xs, y_name, ys, out)
