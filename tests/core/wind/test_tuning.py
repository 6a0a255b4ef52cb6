"""--tune-wind: the innovation likelihood recovers a known noise; bad inputs keep the defaults."""

from __future__ import annotations

import numpy as np
import pytest

from core.wind.estimate import WindSettings, run_filters
from core.wind.kalman import WindFilterRun
from core.wind.observations import WindObservations, speed_direction_from_uv
from core.wind.tuning import TuneData, likelihood_surface, tune_wind
from tests.core.wind.simulation import simulate_reports

BINS_TOP = 5000.0
TRUE = {"r_alt": 2.25, "alpha": 0.2, "q": 0.004}  # 1.5 m/s on the own track, as in paper IV.B


def _simulated(seed: int, seconds: int = 1800, **kw) -> tuple[TuneData, object, object]:
    """East and north components drawn independently from the model with the TRUE noise."""
    rng = np.random.default_rng(seed)
    settings = WindSettings(top_ft=BINS_TOP, variant="components")
    east = simulate_reports(rng, settings.bins, seconds, **TRUE, **kw)
    north = simulate_reports(np.random.default_rng(seed + 1000), settings.bins, seconds, **TRUE,
                             **kw)
    # north on the same reports: redraw its values at east's times and altitudes
    rng2 = np.random.default_rng(seed + 2000)
    k = np.floor(east.t).astype(int)
    c = settings.bins.c_matrix(east.alt_ft)
    v = np.einsum("ij,ij->i", c, north.truth[k]) + rng2.normal(
        0.0, np.sqrt(TRUE["r_alt"] + TRUE["alpha"] * east.d_nm))
    u = east.y
    speed, direction = speed_direction_from_uv(u, v)
    m = len(u)
    obs = WindObservations(east.t, east.aircraft, east.alt_ft, np.zeros(m), np.zeros(m), speed,
                           direction, u, v, np.ones(m, dtype=bool))
    return TuneData(obs, east.d_nm), east, north


def _profile_rms(settings: WindSettings, data: TuneData, east, north) -> float:
    """RMS over all seconds and bins of the estimate against the true components."""
    joint, params = run_filters(settings, data.obs, data.d_nm)
    runs = WindFilterRun.channels_of(joint, params)
    k = np.arange(len(east.truth))
    err = [runs[0].states_at(k)[0] - east.truth, runs[1].states_at(k)[0] - north.truth]
    return float(np.sqrt(np.mean(np.square(err))))


def test_recovers_a_known_noise_and_matches_the_true_settings():
    data, east, north = _simulated(1)
    start = WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0)  # defaults: R_alt 25
    result = tune_wind(data, start)
    assert result.ok, result.message
    chosen = result.settings
    assert TRUE["r_alt"] / 2 < chosen.r_alt < TRUE["r_alt"] * 2
    assert TRUE["q"] / 2 < chosen.q < TRUE["q"] * 2
    assert result.log_likelihood > result.start_log_likelihood
    true = WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0, **TRUE)
    assert result.log_likelihood >= data.log_likelihood(true) - 1e-6 * abs(result.log_likelihood)
    rms_tuned = _profile_rms(chosen, data, east, north)
    rms_true = _profile_rms(true, data, east, north)
    rms_default = _profile_rms(start, data, east, north)
    assert rms_tuned < 1.05 * rms_true
    assert rms_default > 1.2 * rms_true  # the defaults do not fit these reports


def test_too_few_reports_keep_the_settings():
    data, _, _ = _simulated(2, seconds=20)
    start = WindSettings(top_ft=BINS_TOP, variant="components")
    result = tune_wind(data, start)
    assert not result.ok and result.settings == start
    assert "too few reports" in result.message and "\n" not in result.message
    assert result.lines() == [f"wind tuning: {result.message}"]


def test_no_convergence_keeps_the_settings():
    data, _, _ = _simulated(3, seconds=300)
    start = WindSettings(top_ft=BINS_TOP, variant="components")
    result = tune_wind(data, start, max_evaluations=4)
    assert not result.ok and result.settings == start
    assert "did not converge" in result.message


def test_likelihood_surface_peaks_near_the_truth():
    data, _, _ = _simulated(4, seconds=900)
    settings = WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0, **TRUE)
    calls = []
    surf = likelihood_surface(data, settings, points=5, span=9.0,
                              progress=lambda d, t: calls.append((d, t)))
    assert surf.log_lik.shape == (5, 5) and np.isfinite(surf.log_lik).all()
    assert surf.best == pytest.approx((TRUE["r_alt"], TRUE["q"]))  # the centre of the grid
    assert calls[-1] == (25, 25)
    centre = surf.log_lik[2, 2]
    assert surf.log_lik[2, 2] == pytest.approx(data.log_likelihood(settings))
    assert centre > surf.log_lik[2, 0] and centre > surf.log_lik[0, 2]
