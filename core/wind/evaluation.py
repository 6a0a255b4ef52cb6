"""Hold-out evaluation of the wind profile on real data: estimate from some aircraft, predict
others.

The filter estimates from the reports of a random 80% of the aircraft (ground-station mode) and
predicts the winds the other 20% report, each at its altitude, from the state of the previous
second (strictly before the report). Compared, on the reports where every method has a value:

* ``filter``: the Kalman profile (speed and direction filters, or the components variant);
* ``power law``: the initial profile alone (eq. 1 through the first training report), never updated;
* ``persistence``: the last training report within half a bin of the altitude (any aircraft);
* ``bin mean 10 min``: the mean vector of the training reports of the last 10 minutes within half a
  bin of the altitude (a strong, simple baseline that the paper does not discuss).

RMS errors: speed (m/s), direction (deg, wrapped), vector (m/s, magnitude of the difference).
Coverage: the share of held-out reports inside the filter's predictive 95 % circle, the
profile's variance there plus the report's own R = R_alt + α d (d from the own track) on each
component: |e|² ≤ χ²₂(0.95) (σ_u² + σ_v² + 2R)/2. A profile whose ±2σ is honest for aircraft it
has not seen covers about 95 %.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.flight import Flight
from core.vectors import speed_direction_from_uv, uv_from_speed_direction, wrap_deg
from core.wind.estimate import WindSettings, default_settings, estimate_wind, initial_state
from core.wind.observations import WindObservations, wind_observations
from core.wind.own_track import OwnTrack, ground_station
from core.wind.tuning import TuneData

METHODS = ("filter", "power law", "persistence", "bin mean 10 min")
UNTUNED = "filter, not tuned"  # with ``tune``: the settings given (the defaults), beside
CHI2_2_95 = -2.0 * float(np.log(0.05))  # χ²₂'s 95 % point, 5.991


@dataclass(frozen=True)
class HoldoutResult:
    n_reports: int  # held-out reports where every method had a value
    n_train_aircraft: int
    n_test_aircraft: int
    rms: dict[str, dict[str, float]]  # method -> {"speed", "direction", "vector"}
    settings: WindSettings | None = None  # the filter's (tuned on the training aircraft or given)
    seed: int = 0
    coverage: float = float("nan")  # of the held-out reports, inside the predictive 95 % circle

    def to_json(self) -> dict[str, object]:
        return {"seed": self.seed, "reports": self.n_reports,
                "train_aircraft": self.n_train_aircraft, "test_aircraft": self.n_test_aircraft,
                "rms": {m: {k: round(v, 4) for k, v in r.items()} for m, r in self.rms.items()},
                "filter_inside_95": round(self.coverage, 4),
                "settings": self.settings.to_json() if self.settings is not None else None}

    def table(self) -> str:
        lines = [f"{self.n_reports} held-out reports of {self.n_test_aircraft} aircraft "
                 f"(estimated from {self.n_train_aircraft})",
                 f"{'method':<18}{'speed m/s':>10}{'dir deg':>10}{'vector m/s':>12}"]
        for m, r in self.rms.items():
            lines.append(f"{m:<18}{r['speed']:>10.2f}{r['direction']:>10.1f}{r['vector']:>12.2f}")
        lines.append(f"filter's predictive 95 % circle: {100 * self.coverage:.0f} % of the "
                     "held-out reports inside")
        return "\n".join(lines)


def predictive_variance(settings: WindSettings, var_u: NDArray[np.float64],
                        var_v: NDArray[np.float64], d_nm: NDArray[np.float64]
                        ) -> NDArray[np.float64]:
    """σ_u² + σ_v² + 2R: the variance of a report's vector error against the profile, R =
    R_alt + α d (eq. 10–11) taken on each component."""
    return var_u + var_v + 2.0 * (settings.r_alt + settings.alpha * d_nm)


def _window_baselines(train: WindObservations, t: NDArray[np.float64], h: NDArray[np.float64],
                      half_bin: float) -> tuple[NDArray[np.float64], ...]:
    """Persistence and 10-min bin mean (u, v) for each test report (NaN where none)."""
    n = len(t)
    pu, pv, mu, mv = (np.full(n, np.nan) for _ in range(4))
    order = np.argsort(train.alt_ft, kind="stable")
    alt_sorted = train.alt_ft[order]
    for j in range(n):
        lo, hi = np.searchsorted(alt_sorted, [h[j] - half_bin, h[j] + half_bin])
        idx = order[lo:hi]
        idx = idx[train.t[idx] < np.floor(t[j])]
        if idx.size == 0:
            continue
        last = idx[np.argmax(train.t[idx])]
        pu[j], pv[j] = train.u_ms[last], train.v_ms[last]
        recent = idx[train.t[idx] >= t[j] - 600.0]
        if recent.size:
            mu[j], mv[j] = train.u_ms[recent].mean(), train.v_ms[recent].mean()
    return pu, pv, mu, mv


def holdout(flight: Flight, settings: WindSettings | None = None, fraction: float = 0.2,
            seed: int = 0, observations: WindObservations | None = None,
            tune: Callable[[WindSettings, TuneData], WindSettings] | None = None,
            own: OwnTrack | None = None) -> HoldoutResult:
    """One split: ``fraction`` of the aircraft (drawn with ``seed``) held out.

    ``tune``, when given, chooses the filter's settings from the training aircraft alone
    (e.g. :func:`core.wind.tuning.tune_wind`), so the held-out reports play no part in them.
    ``own``: the own track (default: the ground station of the file).
    """
    obs = observations if observations is not None else wind_observations(flight)
    if settings is None:
        settings = default_settings(obs)
    aircraft = np.array(sorted(set(obs.icao24)), dtype=object)
    if len(aircraft) < 2:
        raise ValueError(f"leave-aircraft-out scoring needs at least 2 aircraft with winds, "
                         f"the file has {len(aircraft)}")
    rng = np.random.default_rng(seed)
    n_test = min(max(1, round(fraction * len(aircraft))), len(aircraft) - 1)
    test_ac = set(rng.choice(aircraft, size=n_test, replace=False))
    return held_out(flight, settings, obs, test_ac, seed, tune, own)


def held_out(flight: Flight, settings: WindSettings, obs: WindObservations,
             test_ac: set[str], seed: int = 0,
             tune: Callable[[WindSettings, TuneData], WindSettings] | None = None,
             own: OwnTrack | None = None) -> HoldoutResult:
    """The aircraft ``test_ac`` held out of ``obs`` (:func:`holdout`, a split given)."""
    aircraft = set(obs.icao24)
    is_test = np.array([a in test_ac for a in obs.icao24])
    train, test = obs.subset(~is_test), obs.subset(is_test)
    own = own or ground_station(flight)
    given = settings
    if tune is not None:
        settings = tune(settings, TuneData.from_flight(flight, settings, own, observations=train))
    est = estimate_wind(flight, settings, own, observations=train)
    d_nm = own.distance_nm(test.east_m, test.north_m)
    kept = (settings.bins.contains(test.alt_ft) & (d_nm <= settings.max_distance_nm)
            & (np.floor(test.t - est.t0) >= 1))
    test, d_nm = test.subset(kept), d_nm[kept]
    t, h = test.t, test.alt_ft

    u_f, v_f, var_u, var_v = est.vector_at(t - 1.0, h)  # the previous second's estimate
    x0 = initial_state(settings, est.observations)
    bins = settings.bins
    if "speed" in x0:
        s0 = bins.interpolate(x0["speed"], h)
        u_p, v_p = uv_from_speed_direction(s0, bins.interpolate(x0["direction"], h))
    else:
        u_p, v_p = bins.interpolate(x0["east"], h), bins.interpolate(x0["north"], h)
    pu, pv, mu, mv = _window_baselines(est.observations, t, h, settings.bin_ft / 2)
    preds = {"filter": (u_f, v_f), "power law": (u_p, v_p), "persistence": (pu, pv),
             "bin mean 10 min": (mu, mv)}
    if tune is not None:  # the same aircraft under the settings given, so the gain shows
        untuned = estimate_wind(flight, given, own, observations=train)
        preds[UNTUNED] = untuned.vector_at(t - 1.0, h)[:2]
    ok = np.all([np.isfinite(u) for u, _ in preds.values()], axis=0)
    if not ok.any():
        raise ValueError(f"split {seed}: no held-out report has a prediction from every method "
                         f"(too few reports in the area)")
    rms: dict[str, dict[str, float]] = {}
    s_true, d_true = test.speed_ms[ok], test.direction_deg[ok]
    for name, (u, v) in preds.items():
        s, d = speed_direction_from_uv(u[ok], v[ok])
        dd = wrap_deg(d - d_true)
        rms[name] = {
            "speed": float(np.sqrt(np.mean((s - s_true) ** 2))),
            "direction": float(np.sqrt(np.mean(dd**2))),
            "vector": float(np.sqrt(np.mean((u[ok] - test.u_ms[ok]) ** 2
                                            + (v[ok] - test.v_ms[ok]) ** 2))),
        }
    e2 = (u_f[ok] - test.u_ms[ok]) ** 2 + (v_f[ok] - test.v_ms[ok]) ** 2
    var = predictive_variance(settings, var_u[ok], var_v[ok], d_nm[ok])
    covered = float(np.mean(e2 <= CHI2_2_95 * var / 2.0))
    return HoldoutResult(int(ok.sum()), len(aircraft) - len(test_ac), len(test_ac), rms,
                         settings, seed, covered)


@dataclass(frozen=True)
class HoldoutScore:
    """Several leave-aircraft-out splits of one file: mean RMS per split (``viz-app score``)."""

    flight: str
    settings: WindSettings
    share: float
    seeds: tuple[int, ...]
    tuned: bool
    splits: tuple[HoldoutResult, ...]
    skipped: tuple[str, ...] = ()  # one line per split that could not be scored

    @property
    def n_reports(self) -> int:
        return sum(r.n_reports for r in self.splits)

    def coverage(self) -> float:
        """Mean share of held-out reports inside the filter's predictive 95 % circle."""
        return float(np.mean([r.coverage for r in self.splits]))

    @property
    def methods(self) -> tuple[str, ...]:
        """``METHODS``, with ``UNTUNED`` after the filter when the settings were tuned."""
        return ("filter", UNTUNED, *METHODS[1:]) if self.tuned else METHODS

    def mean(self) -> dict[str, dict[str, float]]:
        return {m: {k: float(np.mean([r.rms[m][k] for r in self.splits]))
                    for k in ("speed", "direction", "vector")} for m in self.methods}

    def table(self) -> str:
        head = (f"{self.flight}: {len(self.splits)} split(s) holding out "
                f"{100 * self.share:.0f} % of the aircraft (seeds {self.seeds[0]}-"
                f"{self.seeds[-1]}), {self.n_reports} held-out reports in all; mean RMS per "
                f"split; filter settings {'tuned on each split' if self.tuned else 'as given'}")
        width = max(18, *(len(m) + 2 for m in self.methods))
        lines = [head, f"{'method':<{width}}{'speed m/s':>10}{'dir deg':>10}{'vector m/s':>12}"]
        mean = self.mean()
        best = min(mean, key=lambda m: mean[m]["vector"])
        for m, r in mean.items():
            mark = "  <- best" if m == best else ""
            lines.append(f"{m:<{width}}{r['speed']:>10.2f}{r['direction']:>10.1f}"
                         f"{r['vector']:>12.2f}{mark}")
        if self.tuned:
            gain = [r.rms["filter"]["vector"] - r.rms[UNTUNED]["vector"] for r in self.splits]
            lines.append(f"tuning: {np.mean(gain):+.2f} m/s vector RMS against the settings "
                         f"given, better on {sum(g < 0 for g in gain)} of {len(gain)} splits")
        lines.append(f"filter's predictive 95 % circle: {100 * self.coverage():.0f} % of the "
                     "held-out reports inside (mean over splits)")
        lines += [f"  skipped: {why}" for why in self.skipped]
        return "\n".join(lines)

    def to_json(self) -> dict[str, object]:
        return {"flight": self.flight, "holdout_share": self.share, "seeds": list(self.seeds),
                "tuned": self.tuned, "settings": self.settings.to_json(),
                "reports": self.n_reports,
                "mean_rms": {m: {k: round(v, 4) for k, v in r.items()}
                             for m, r in self.mean().items()},
                "filter_inside_95": round(self.coverage(), 4),
                "splits": [r.to_json() for r in self.splits], "skipped": list(self.skipped)}


def score(flight: Flight, settings: WindSettings | None = None, share: float = 0.2,
          splits: int = 10, seed: int = 0,
          tune: Callable[[WindSettings, TuneData], WindSettings] | None = None,
          progress: Callable[[int, int], None] | None = None,
          observations: WindObservations | None = None) -> HoldoutScore:
    """``splits`` leave-aircraft-out splits with seeds ``seed``, ``seed + 1``, ...

    ``settings`` None: the defaults for the reports' kind (:mod:`core.wind.defaults`).

    Raises ValueError when no split could be scored.
    """
    obs = observations if observations is not None else wind_observations(flight)
    if settings is None:
        settings = default_settings(obs)
    results, skipped = [], []
    seeds = tuple(range(seed, seed + splits))
    for i, s in enumerate(seeds):
        try:
            results.append(holdout(flight, settings, share, s, observations=obs, tune=tune))
        except ValueError as exc:
            skipped.append(str(exc))
        if progress is not None:
            progress(i + 1, len(seeds))
    if not results:
        raise ValueError(f"no split could be scored: {skipped[0]}")
    return HoldoutScore(flight.path.name, settings, share, seeds, tune is not None,
                        tuple(results), tuple(skipped))
