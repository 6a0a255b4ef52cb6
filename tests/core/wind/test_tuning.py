"""--tune-wind: the innovation likelihood recovers a known noise; bad inputs keep the defaults."""

from __future__ import annotations

import numpy as np
import pytest

from core.wind.estimate import WindSettings
from core.wind.tuning import likelihood_surface, tune_wind
from tests.core.wind.simulation import BINS_TOP, TRUE, profile_rms, simulated_components


def test_recovers_a_known_noise_and_matches_the_true_settings():
    data, east, north = simulated_components(1)
    start = WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0)  # defaults: R_alt 25
    result = tune_wind(data, start)
    assert result.ok, result.message
    chosen = result.settings
    assert TRUE["r_alt"] / 2 < chosen.r_alt < TRUE["r_alt"] * 2
    assert TRUE["q"] / 2 < chosen.q < TRUE["q"] * 2
    assert result.log_likelihood > result.start_log_likelihood
    true = WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0, **TRUE)
    assert result.log_likelihood >= data.log_likelihood(true) - 1e-6 * abs(result.log_likelihood)
    rms_tuned = profile_rms(chosen, data, east, north)
    rms_true = profile_rms(true, data, east, north)
    rms_default = profile_rms(start, data, east, north)
    assert rms_tuned < 1.05 * rms_true
    assert rms_default > 1.2 * rms_true  # the defaults do not fit these reports


def test_too_few_reports_keep_the_settings():
    data, _, _ = simulated_components(2, seconds=20)
    start = WindSettings(top_ft=BINS_TOP, variant="components")
    result = tune_wind(data, start)
    assert not result.ok and result.settings == start
    assert "too few reports" in result.message and "\n" not in result.message
    assert result.lines() == [f"wind tuning: {result.message}"]


def test_no_convergence_keeps_the_settings():
    data, _, _ = simulated_components(3, seconds=300)
    start = WindSettings(top_ft=BINS_TOP, variant="components")
    result = tune_wind(data, start, max_evaluations=4)
    assert not result.ok and result.settings == start
    assert "did not converge" in result.message


def test_likelihood_surface_peaks_near_the_truth():
    data, _, _ = simulated_components(4, seconds=900)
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
