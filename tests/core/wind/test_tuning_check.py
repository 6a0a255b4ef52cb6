"""The checked tuning (``--tune-wind``, *Tune from data*): with lasting per-aircraft errors the
bias-aware likelihood recovers both the bias spread and R where the white-noise likelihood
does not; on the Schiphol hour's Mode-S winds a fit that predicts aircraft left out of the
profile worse than the given settings is reported and not applied."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core import load_flight
from core.flight import Flight
from core.wind.estimate import WindSettings
from core.wind.observations import WindObservations, speed_direction_from_uv, wind_observations
from core.wind.tuning import TuneData, tune_wind, with_bias
from core.wind.tuning_check import FIT_EVALUATIONS, checked_tuning, folds
from tests.conftest import SAMPLES
from tests.core.wind.simulation import simulate_reports

BINS_TOP = 5000.0
R_ALT, ALPHA, Q, BIAS_VAR = 2.25, 0.2, 0.004, 9.0  # a bias of 3 m/s per aircraft and channel


def _biased(seed: int) -> TuneData:
    """East and north components with a lasting bias per aircraft visit (σ_b = 3 m/s, drawn
    apart for each channel) on the model's own white noise."""
    rng = np.random.default_rng(seed)
    bins = WindSettings(top_ft=BINS_TOP).bins
    east = simulate_reports(rng, bins, 1800, R_ALT, ALPHA, Q, bias_var=BIAS_VAR,
                            bias_tau_s=36000.0)
    north = simulate_reports(np.random.default_rng(seed + 1000), bins, 1800, R_ALT, ALPHA, Q)
    k = np.floor(east.t).astype(int)
    visits = sorted(set(east.aircraft))
    bias = dict(zip(visits, rng.normal(0.0, np.sqrt(BIAS_VAR), len(visits)), strict=True))
    c = bins.c_matrix(east.alt_ft)
    v = (np.einsum("ij,ij->i", c, north.truth[k]) + np.array([bias[a] for a in east.aircraft])
         + rng.normal(0.0, np.sqrt(R_ALT + ALPHA * east.d_nm)))
    u = east.y
    speed, direction = speed_direction_from_uv(u, v)
    m = len(u)
    obs = WindObservations(east.t, east.aircraft, east.alt_ft, np.zeros(m), np.zeros(m), speed,
                           direction, u, v, np.ones(m, dtype=bool))
    return TuneData(obs, east.d_nm)


@pytest.mark.slow
def test_the_bias_aware_fit_recovers_the_bias_and_r_where_white_noise_does_not() -> None:
    data = _biased(3)
    start = WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0)
    aware = tune_wind(data, with_bias(start), max_evaluations=FIT_EVALUATIONS)
    assert aware.ok, aware.message
    assert BIAS_VAR / 2 < aware.settings.bias_var < BIAS_VAR * 2
    assert R_ALT / 2 < aware.settings.r_alt < R_ALT * 2
    white = tune_wind(data, start, max_evaluations=FIT_EVALUATIONS)
    assert white.ok and white.settings.bias_var == 0.0
    assert white.settings.r_alt > 2 * R_ALT  # the lasting errors taken for report noise


def test_every_aircraft_is_left_out_once() -> None:
    obs = _biased(4).obs
    groups = folds(obs)
    assert len(groups) == 5 and set().union(*groups) == set(obs.icao24)
    assert sum(len(g) for g in groups) == len(set(obs.icao24))


@pytest.mark.slow
def test_a_fit_that_predicts_unseen_aircraft_worse_is_not_applied(
        schiphol_flight: Flight) -> None:
    start = WindSettings()
    white = checked_tuning(schiphol_flight, start, bias=False,  # the likelihood of the paper
                           objective="likelihood")
    check = white.check
    assert check is not None and check.n_reports > 5000
    assert check.tuned > check.given  # as measured before: R shrinks to the aircraft's offsets
    assert not white.ok and white.settings == start
    assert "worse than the given settings" in white.message
    assert check.fitted["r_alt"] < start.r_alt / 4  # the fit itself moved far
    assert set(check.baselines) == {"power law", "persistence", "bin mean 10 min"}


def test_an_unchecked_fit_to_mode_s_winds_is_not_applied() -> None:
    """One climb's own Mode-S-derived winds: too few aircraft to leave some out, so the
    likelihood's fit (which takes R_alt to its bound there) is reported, not applied; the same
    reports marked as reported winds get the fit, said to be unchecked."""
    flight = load_flight(SAMPLES / "climb_qar_a320.csv")
    obs = wind_observations(flight)
    start = WindSettings()
    derived = checked_tuning(flight, start, observations=obs)
    assert not derived.ok and derived.settings == start and derived.check is None
    assert "cannot be checked here" in derived.message and "1 aircraft" in derived.message
    reported = checked_tuning(flight, start, observations=dataclasses.replace(
        obs, derived=np.zeros(len(obs), dtype=bool)))
    assert reported.ok and reported.settings != start
    assert "not checked on held-out aircraft" in reported.message
