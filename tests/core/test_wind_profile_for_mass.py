"""The two papers meet: a target without an air vector takes its wind from the wind profile."""

from __future__ import annotations

import pandas as pd

from core.flight import load_flight
from core.mass.estimate import estimate_mass, prepare_mass_run
from core.wind.estimate import estimate_wind
from tests.conftest import SAMPLES


def test_plain_adsb_target_uses_the_profile_built_by_the_other_aircraft(tmp_path):
    frame = pd.read_csv(SAMPLES / "sample.csv")
    target = frame["icao24"] == "48a737"
    frame.loc[target, ["tas", "heading", "wind_speed", "wind_direction"]] = None
    path = tmp_path / "plain_target.csv"
    frame.to_csv(path, index=False)
    flight = load_flight(path)
    wind = estimate_wind(flight)
    assert "48a737" not in set(wind.observations.icao24)  # its winds are really gone
    run = prepare_mass_run(flight, target="48a737", wind_profile=wind, particles=2000)
    assert run.segment.wind_source == "wind profile"
    assert (run.segment.table["var_vwx"] > 0).all()  # the profile's variance is carried
    # the sample is flown with openap's physics: its stated thrust-model error is 0.02
    est = estimate_mass(flight, target="48a737", wind_profile=wind, particles=5000, seed=0,
                        thrust_error=0.02)
    assert abs(est.mass_kg - 60000.0) / 60000.0 < 0.03
    assert abs(est.eta - 0.96) < 0.03  # effective η = η τ
