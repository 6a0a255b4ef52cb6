"""The two papers meet: a target without an air vector takes its wind from the wind profile."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from core.flight import load_flight
from core.mass.estimate import estimate_mass, prepare_mass_run
from core.wind.estimate import estimate_wind
from tests.conftest import SAMPLES

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo


def test_plain_adsb_target_uses_the_profile_built_by_the_other_aircraft(tmp_path):
    frame = pd.read_csv(SAMPLES / "sample.csv")
    target = frame["icao24"] == "48a737"
    frame.loc[target, ["tas", "heading", "wind_speed", "wind_direction"]] = None
    path = tmp_path / "plain_target.csv"
    frame.to_csv(path, index=False)
    flight = load_flight(path)
    wind = estimate_wind(flight)
    assert "48a737" not in set(wind.observations.icao24)  # its winds are really gone
    run = prepare_mass_run(flight, target="48a737", wind_profile=wind, particles=2000,
                           segment_choice="longest")
    assert run.segment.wind_source == "wind profile"
    assert (run.segment.table["var_vwx"] > 0).all()  # the profile's variance is carried
    # the sample is flown with openap's physics: its stated thrust-model error is 0.02. One
    # seed's run is a draw (another CPU's exp/log rounding changes which particles survive):
    # measured over seeds 0–19 with numpy's default and its baseline SIMD kernels, single runs
    # are −4.4 to +4.3 % off (7 of 40 beyond 3 %), η −0.041 to +0.038; the median of five
    # seeds is asked, beyond what any single run of the 40 did.
    runs = [estimate_mass(flight, target="48a737", wind_profile=wind, particles=5000,
                          seed=seed, thrust_error=0.02, segment_choice="longest")
            for seed in range(5)]
    errors = [r.mass_kg / 60000.0 - 1.0 for r in runs]
    assert abs(np.median(errors)) < 0.05, errors
    assert abs(np.median([r.eta for r in runs]) - 0.96) < 0.05  # effective η = η τ


def test_a_profile_away_from_its_own_track_carries_alpha_times_the_distance():
    """α·d (eq. 10) at d NM from the own track is added to the profile's variance; at the own
    track none. In time the filter's P already grows by Q each second after its last update."""
    flight = load_flight(SAMPLES / "sample.csv")
    wind = estimate_wind(flight)
    s, own = wind.settings, wind.own
    t_mid = wind.t0 + wind.n_steps // 2
    x0, y0 = own.east_m[0], own.north_m[0]
    alt = np.array([3000.0])
    base = wind.vector_at(np.array([t_mid]), alt)
    np.testing.assert_allclose(wind.vector_for(np.array([t_mid]), alt, [x0], [y0]), base)
    far = wind.vector_for(np.array([t_mid]), alt, [x0 + 40 * 1852.0], [y0])  # 40 NM east
    np.testing.assert_allclose(far[:2], base[:2])
    np.testing.assert_allclose(far[2] - base[2], s.alpha * 40.0, rtol=1e-6)
    np.testing.assert_allclose(far[3] - base[3], s.alpha * 40.0, rtol=1e-6)
    end = wind.t0 + wind.n_steps - 1
    later = wind.vector_at(np.array([end + 86400.0]), alt)  # a day after: persistence, ...
    assert (later[2] - wind.vector_at(np.array([end]), alt)[2])[0] >= s.q * 86400.0  # unsure


def test_the_mass_segment_takes_the_profile_with_that_variance(tmp_path):
    frame = pd.read_csv(SAMPLES / "sample.csv")
    frame.loc[frame["icao24"] == "48a737", ["tas", "heading", "wind_speed",
                                            "wind_direction"]] = None
    path = tmp_path / "plain_target.csv"
    frame.to_csv(path, index=False)
    flight = load_flight(path)
    wind = estimate_wind(flight)
    run = prepare_mass_run(flight, target="48a737", wind_profile=wind, particles=1000,
                           segment_choice="longest")
    tb = run.segment.table
    rep = flight.track("48a737").sort_values("timestamp")
    east = np.interp(tb["t"], rep["timestamp"], rep["east_m"])
    north = np.interp(tb["t"], rep["timestamp"], rep["north_m"])
    expected = wind.vector_for(tb["t"].to_numpy(), tb["alt_ft"].to_numpy(), east, north)
    np.testing.assert_allclose(tb["var_vwx"], expected[2], rtol=1e-6)
    assert (tb["var_vwx"] > wind.vector_at(tb["t"].to_numpy(), tb["alt_ft"].to_numpy())[2]).all()
