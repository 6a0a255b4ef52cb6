"""Noise defaults by kind of report: reported (AMDAR-style) and Mode-S-derived winds."""

from __future__ import annotations

import dataclasses

import numpy as np

from core import load_flight
from core.wind import (
    NOISE_DEFAULTS,
    WindSettings,
    estimate_wind,
    report_kind,
    wind_observations,
    with_kind_defaults,
)
from tests.conftest import SAMPLES
from tests.core.wind.simulation import BINS_TOP, TRUE, profile_rms, simulated_components


def test_the_kind_is_the_reports_majority_and_given_settings_stay():
    obs = wind_observations(load_flight(SAMPLES / "sample.csv"))
    assert report_kind(obs) == "reported"
    half = dataclasses.replace(obs, derived=np.arange(len(obs)) % 2 == 0)
    assert report_kind(half) == "derived"
    assert report_kind(obs.subset(np.zeros(len(obs), dtype=bool))) == "derived"
    s = with_kind_defaults(WindSettings(r_alt=7.0), obs, frozenset({"r_alt"}))
    assert s.r_alt == 7.0 and s.alpha == NOISE_DEFAULTS["reported"].alpha
    assert s.direction_scale == NOISE_DEFAULTS["reported"].direction_scale


def test_estimate_without_settings_takes_the_files_kind():
    est = estimate_wind(load_flight(SAMPLES / "sample.csv"))
    assert est.settings.r_alt == NOISE_DEFAULTS["reported"].r_alt
    est = estimate_wind(load_flight(SAMPLES / "climb_qar_a320.csv"))  # Mode-S-derived winds
    assert est.settings.r_alt == NOISE_DEFAULTS["derived"].r_alt == WindSettings().r_alt


def test_reported_defaults_are_near_the_true_noise_where_the_mode_s_ones_are_not():
    """On reports drawn from the filter's model with 1.5 m/s white noise (seeds not used to
    choose the defaults), the reported kind's defaults give a profile within 1.2x of the
    filter given the true noise; Mode-S's do not."""
    for seed in (21, 22):
        data, east, north = simulated_components(seed, derived=False)
        base = {"top_ft": BINS_TOP, "variant": "components", "p0": 4.0}
        true = profile_rms(WindSettings(**base, **TRUE), data, east, north)
        reported = profile_rms(WindSettings(**base, **NOISE_DEFAULTS["reported"].settings()),
                               data, east, north)
        derived = profile_rms(WindSettings(**base, **NOISE_DEFAULTS["derived"].settings()),
                              data, east, north)
        assert reported < 1.2 * true, (seed, reported, true)
        assert derived > 1.2 * true, (seed, derived, true)
