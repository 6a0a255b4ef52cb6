"""The leave-aircraft-out fit (``--tune-wind`` on Mode-S-derived winds): its score is what it
says, blind to a common scale of the variances as the Kalman gain is, and on real Mode-S hours
the settings it fits on some aircraft predict other aircraft better than the defaults and the
baselines."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core import load_flight
from core.flight import Flight
from core.wind import UNTUNED, TuneData, WindSettings, estimate_wind, holdout, wind_observations
from core.wind.held_out_tuning import LeaveOutScore
from core.wind.tuning_check import checked_tuning, choose_objective
from tests.conftest import SAMPLES


@pytest.fixture(scope="module")
def sample() -> Flight:
    return load_flight(SAMPLES / "sample.csv")


def test_each_group_is_predicted_by_the_others_alone(sample: Flight) -> None:
    obs = wind_observations(sample)
    score = LeaveOutScore(sample, obs, WindSettings(), folds=3, seed=2)
    assert len(score.folds) == 3
    predicted = 0
    for fold in score.folds:
        train, out = set(fold.train.icao24), set(fold.aircraft)
        assert train and not train & out  # no left-out aircraft in its own profile
        assert train | out == set(obs.icao24)
        predicted += len(fold.t)
    inside = WindSettings().bins.contains(obs.alt_ft) & (
        score.own.distance_nm(obs.east_m, obs.north_m) <= WindSettings().max_distance_nm)
    assert predicted == score.n_reports == int(inside.sum()) - int(
        (inside & (obs.t - np.floor(obs.t.min()) < 1)).sum())  # each report once
    # the pooled RMS, computed here from the estimates of each fold's training reports
    s = WindSettings()
    sq, n = 0.0, 0
    for fold in score.folds:
        est = estimate_wind(sample, s, score.own, observations=fold.train)
        keep = fold.t - est.t0 >= 1
        u, v, _, _ = est.vector_at(fold.t[keep] - 1, fold.alt_ft[keep])
        sq += np.sum((u - fold.u_ms[keep]) ** 2 + (v - fold.v_ms[keep]) ** 2)
        n += keep.sum()
    assert score(s) == pytest.approx(np.sqrt(sq / n), rel=1e-12)


def test_the_score_is_blind_to_a_common_scale_and_the_spread_is_not(sample: Flight) -> None:
    """Scaling R_alt, α, Q and P0 by c leaves the gain, so the profile, as it is (the fit's
    step 2 relies on it) and divides the claimed spread |e|²/var by c."""
    score = LeaveOutScore(sample, wind_observations(sample), WindSettings())
    s = WindSettings(r_alt=3.0, alpha=0.2, q=0.002)
    c = 7.5
    scaled = dataclasses.replace(s, r_alt=3.0 * c, alpha=0.2 * c, q=0.002 * c, p0=s.p0 * c)
    a, b = score.predict(s), score.predict(scaled)
    assert b.rms == pytest.approx(a.rms, rel=1e-9) and b.n == a.n
    assert b.spread == pytest.approx(a.spread / c, rel=1e-9)
    other = score.predict(dataclasses.replace(s, r_alt=3.0 * c))  # one variance alone: moves
    assert abs(other.rms - a.rms) > 1e-3


def test_the_objective_follows_the_kind_of_report(sample: Flight) -> None:
    obs = wind_observations(sample)
    assert choose_objective("auto", obs) == "likelihood"  # reported winds
    derived = dataclasses.replace(obs, derived=np.ones(len(obs), dtype=bool))
    assert choose_objective("auto", derived) == "held-out"
    assert choose_objective("held-out", obs) == "held-out"
    with pytest.raises(ValueError, match="tuning objective"):
        choose_objective("magic", obs)


@pytest.mark.slow
def test_fitted_on_some_aircraft_it_predicts_the_others_better(schiphol_flight: Flight) -> None:
    """Real Mode-S winds, the Schiphol hour: three leave-20 %-out splits (seeds 0-2, as
    ``viz-app score --tune-wind``), each fitted on its training aircraft alone. On average the
    tuned profile predicts the held-out aircraft better than the defaults and every baseline."""
    obs = wind_observations(schiphol_flight)
    results = []

    def tune(s: WindSettings, data: TuneData) -> WindSettings:
        results.append(checked_tuning(schiphol_flight, s, observations=data.obs))
        return results[-1].settings

    tuned, given = [], []
    for seed in range(3):
        given.append(holdout(schiphol_flight, WindSettings(), 0.2, seed, observations=obs))
        tuned.append(holdout(schiphol_flight, WindSettings(), 0.2, seed, observations=obs,
                             tune=tune))
    for t, g in zip(tuned, given, strict=True):  # the untuned filter scored beside the tuned
        assert t.rms[UNTUNED] == pytest.approx(g.rms["filter"], rel=1e-12)
    mean = {m: np.mean([r.rms[m]["vector"] for r in given]) for m in given[0].rms}
    tuned_mean = np.mean([r.rms["filter"]["vector"] for r in tuned])
    assert tuned_mean < mean["filter"] - 0.1, (tuned_mean, mean)
    for baseline in ("power law", "persistence", "bin mean 10 min"):
        assert tuned_mean < mean[baseline], (baseline, tuned_mean, mean)
    # its ±2σ, scaled to the training aircraft's errors, holds for the unseen ones (the
    # defaults' R of 25 (m/s)² is wider than they need: nearly every report inside)
    coverage = np.mean([r.coverage for r in tuned])
    assert 0.90 <= coverage <= 0.98 < np.mean([r.coverage for r in given]), coverage
    for r in results:  # the JSON states the ranges this fit searched, and its values lie in them
        out = r.to_json()
        assert out["objective"] == "held-out" and out["bounds"]["r_alt"] == [0.01, 10000.0]
        for name, (lo, hi) in out["bounds"].items():
            assert lo <= getattr(r.settings, name) <= hi, name
        check = r.check  # and the check on the folds of its own aircraft says the same
        assert check is not None and 0.90 <= check.tuned_inside < check.given_inside, check
        assert f"fitted {100 * check.tuned_inside:.0f} %" in check.line()
