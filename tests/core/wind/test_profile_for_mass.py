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
