"""``--tune-wind`` and *Tune from data*: a fit to the data's kind, kept only when it predicts
aircraft it has not seen better than the given settings.

The innovation likelihood of :mod:`core.wind.tuning` treats every report's error as new each
second. Mode-S winds carry errors that last for an aircraft's track (its heading and airspeed
offsets), and under that likelihood a fit shrinks R until every aircraft's offset is believed:
on the Schiphol hour it predicted held-out aircraft 46 % worse than the defaults (6.76 against
4.64 m/s vector RMS over five splits). The per-aircraft bias as a random effect in the same
likelihood repairs most of that loss, not all (4.54 against 4.30 over ten splits). So the fit
here

1. chooses its objective (:func:`choose_objective`): for Mode-S-derived winds the
   leave-aircraft-out score itself, minimised (:mod:`core.wind.held_out_tuning`); for reported
   (AMDAR-style) winds, whose errors are the white noise the likelihood assumes, the
   likelihood with the per-aircraft bias on (:mod:`core.wind.aircraft_bias`; its variance and
   correlation time fitted with R_alt, Q, α, the direction scale);
2. is scored on aircraft left out of the profile: the aircraft in :data:`FOLDS` groups
   (:func:`folds`, seed :data:`CHECK_SEED`, other groups than the held-out fit's), each left
   out once and its reports predicted from the others' (:func:`core.wind.evaluation.held_out`),
   with the fitted and with the given settings, beside the baselines. The settings are fitted
   on all aircraft, so this checks the settings, not their fit (``viz-app score --tune-wind``
   fits each split on its training aircraft alone);
3. is kept only when its pooled vector RMS is below the given settings'; otherwise the
   result says so and keeps the given settings.

A file with fewer than :data:`MIN_AIRCRAFT` aircraft with winds cannot spare any: the fit is
the likelihood's, made on all of them. For reported winds it is applied and the result says it
was not checked; for Mode-S-derived winds, where the likelihood is known to mislead, it is not
applied (a single climb's own winds: R_alt fell to its bound, 0.01).
"""

from __future__ import annotations

import math
from dataclasses import replace

from core.flight import Flight
from core.wind.defaults import report_kind
from core.wind.estimate import WindSettings
from core.wind.evaluation import held_out
from core.wind.held_out_tuning import (
    MIN_AIRCRAFT,
    LeaveOutScore,
    aircraft_groups,
    fit_score,
    held_out_bounds,
)
from core.wind.observations import WindObservations, wind_observations
from core.wind.own_track import OwnTrack
from core.wind.tuning import (
    BOUNDS,
    MAX_EVALUATIONS,
    OBJECTIVES,
    HeldOutCheck,
    Progress,
    TuneData,
    TuneResult,
    tune_wind,
    with_bias,
)

FOLDS = 5
# likelihood runs a fit may take: two more settings than the white-noise fit's (the bias's
# variance and time), and its bound: the sample's 30 minutes converge in 302
FIT_EVALUATIONS = 2 * MAX_EVALUATIONS
CHECK_SEED = 0


def folds(obs: WindObservations, k: int = FOLDS, seed: int = CHECK_SEED) -> list[set[str]]:
    """The aircraft in ``k`` groups of about equal size (shuffled with ``seed``): each is held
    out once."""
    return aircraft_groups(obs, k, seed)


def held_out_check(flight: Flight, given: WindSettings, tuned: WindSettings,
                   obs: WindObservations, own: OwnTrack | None = None
                   ) -> HeldOutCheck | None:
    """Both settings' vector RMS over the folds (every aircraft's reports predicted from the
    others'), pooled over the reports, and the baselines'; None when no fold has a held-out
    report in the area."""
    sums: dict[str, float] = {}
    inside = {"given": 0.0, "tuned": 0.0}
    n = 0
    for group in folds(obs):
        try:
            g = held_out(flight, given, obs, group, own=own)
            t = held_out(flight, tuned, obs, group, own=own)
        except ValueError:  # no report of this group in the area: nothing to score
            continue
        if t.n_reports != g.n_reports:  # the same reports, or no comparison
            continue
        n += g.n_reports
        inside["given"] += g.n_reports * g.coverage
        inside["tuned"] += t.n_reports * t.coverage
        for m, v in {**g.rms, "tuned": t.rms["filter"]}.items():
            key = "given" if m == "filter" else m
            sums[key] = sums.get(key, 0.0) + g.n_reports * v["vector"] ** 2
    if n == 0:
        return None
    rms = {k: math.sqrt(v / n) for k, v in sums.items()}
    fitted = {k: float(getattr(tuned, k)) for k in BOUNDS}
    return HeldOutCheck(rms.pop("given"), rms.pop("tuned"), rms, n, len(set(obs.icao24)),
                        fitted, inside["given"] / n, inside["tuned"] / n)


def choose_objective(objective: str, obs: WindObservations) -> str:
    """``"auto"``: the leave-aircraft-out score for Mode-S-derived winds (errors that last
    for an aircraft's track, which the likelihood misreads) when there are enough aircraft to
    leave some out, the likelihood for reported (AMDAR-style) winds, whose white errors are
    what the likelihood assumes."""
    if objective != "auto":
        if objective not in OBJECTIVES:
            raise ValueError(f"tuning objective must be auto or one of {', '.join(OBJECTIVES)}, "
                             f"got {objective!r}")
        return objective
    enough = len(set(obs.icao24)) >= MIN_AIRCRAFT
    return "held-out" if report_kind(obs) == "derived" and enough else "likelihood"


def fit_held_out(flight: Flight, start: WindSettings, obs: WindObservations, data: TuneData,
                 own: OwnTrack | None, progress: Progress | None) -> TuneResult:
    """The leave-aircraft-out fit (:mod:`core.wind.held_out_tuning`) on the file's reports
    ``obs`` as a :class:`TuneResult`; ``data``: those in the area, for the log-likelihoods
    beside it (of the paper's model, for reference)."""
    fit = fit_score(LeaveOutScore(flight, obs, start, own), start, progress)
    try:
        ll0, ll = data.log_likelihood(start), data.log_likelihood(fit.settings)
    except ValueError:
        ll0 = ll = math.nan
    return TuneResult(fit.settings, start, fit.names, fit.ok, fit.message, ll, ll0, fit.runs,
                      fit.seconds, objective="held-out", bounds=held_out_bounds())


def _not_applied(result: TuneResult, start: WindSettings, why: str) -> TuneResult:
    """A fit to Mode-S-derived winds that cannot be checked on aircraft left out."""
    return replace(result, settings=start, ok=False,
                   message=f"not applied: a fit to Mode-S-derived winds is applied only when it "
                           f"predicts aircraft left out of the profile better, and it cannot be "
                           f"checked here ({why}): keeping the given settings")


def checked_tuning(flight: Flight, start: WindSettings, own: OwnTrack | None = None,
                   observations: WindObservations | None = None,
                   progress: Progress | None = None, bias: bool = True,
                   objective: str = "auto") -> TuneResult:
    """The fit of the module docstring (``bias=False``: the white-noise likelihood alone;
    ``objective``: see :func:`choose_objective`)."""
    obs = observations if observations is not None else wind_observations(flight)
    chosen = choose_objective(objective, obs)
    data = TuneData.from_flight(flight, start, own, obs)  # the area: the same for every fit
    n_aircraft = len(set(obs.icao24))
    derived = report_kind(obs) == "derived"
    few = f"the file has {n_aircraft} aircraft with winds, {MIN_AIRCRAFT} needed"
    if derived and n_aircraft < MIN_AIRCRAFT and not data.too_few:  # no fit could be applied
        ll = data.log_likelihood(start)
        unfitted = TuneResult(start, start, tuple(data.parameters(start)), False, "", ll, ll, 1,
                              0.0)
        return _not_applied(unfitted, start, few)
    if chosen == "held-out" and not data.too_few:
        result = fit_held_out(flight, start, obs, data, own, progress)
    else:  # (too few reports: the likelihood's fit says so in its words)
        result = tune_wind(data, with_bias(start) if bias else start, progress, FIT_EVALUATIONS)
    if not result.ok:
        return replace(result, settings=start)
    check = (held_out_check(flight, start, result.settings, obs, own)
             if n_aircraft >= MIN_AIRCRAFT else None)
    if check is None:
        why = few if n_aircraft < MIN_AIRCRAFT else "none has a report in the area"
        if derived:  # the likelihood misleads on these: not unchecked
            return _not_applied(result, start, why)
        return replace(result, message=f"{result.message}; not checked on held-out aircraft "
                                       f"({why})")
    result = replace(result, check=check)
    if not check.better:
        return replace(result, settings=start, ok=False,
                       message=f"the fit predicts aircraft left out of the profile worse than "
                               f"the given settings ({check.tuned:.2f} against "
                               f"{check.given:.2f} m/s): keeping the given settings")
    return replace(result, message=f"{result.message}; better on aircraft left out of the "
                                   f"profile")
