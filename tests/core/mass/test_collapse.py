"""A collapsed cloud is named as such (core.mass.collapse), and the tab's default answer on
the bundled sample is an honest one: covered, inside its prior's band, not collapsed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core import load_flight
from core.mass import MassSettings, estimate_mass, prepare_mass_run
from core.mass.collapse import COLLAPSE_ESS, collapse_of
from core.wind import estimate_wind
from tests.conftest import SAMPLES

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo

TAB_PARTICLES = 10_000  # the browser tab's default (viz_app/shared/guard.py)


def test_the_rule_on_hand_made_ess_series() -> None:
    healthy = [5000.0] * 30
    assert not collapse_of(healthy, 10_000).collapsed
    last = collapse_of([*healthy, 1.0], 10_000)  # all weight on one particle at the end
    assert last.collapsed and last.ess_last == 1.0 and last.low_recent == 1
    assert "ESS 1 of 10,000" in last.note() and "more particles" in last.note()
    often = [5000.0] * 20 + [3.0] * 6 + [5000.0] * 4  # 6 of the last 10 under the threshold
    assert collapse_of(often, 10_000).collapsed
    assert not collapse_of([5000.0] * 20 + [3.0] * 4 + [5000.0] * 6, 10_000).collapsed
    assert not collapse_of([], 10).collapsed and collapse_of([], 10).note() == ""


@pytest.fixture(scope="module")
def sample():
    flight = load_flight(SAMPLES / "sample.csv")
    return flight, estimate_wind(flight)


def test_a_collapsed_run_says_so_and_claims_no_fit(sample) -> None:
    """n1 (a noise smaller than the sample's) at 1,000 particles on the 120-s climb: the
    weights rest on a few particles at the end, whatever the seed (4 of 4 measured)."""
    flight, wind = sample
    for seed in range(3):
        e = estimate_mass(flight, MassSettings(particles=1000, seed=seed, noise_model="n1",
                                               segment_choice="longest"), wind_profile=wind)
        assert e.collapsed and e.collapse is not None and e.collapse.ess_last < COLLAPSE_ESS
        assert e.converged_after_s is None
        text = "\n".join(e.summary_lines())
        assert "collapsed, not converged" in text and "WARNING collapsed cloud" in text
        assert "predictive coverage not judged" in text and "% of observations" not in text
        out = json.loads(json.dumps(e.to_json()))
        assert out["collapse"]["collapsed"] is True


def test_the_tab_default_on_the_sample_is_honest_over_seeds(sample) -> None:
    """Every default of the Mass tab (auto segment, auto noise, 10,000 particles) on
    sample.csv: the take-off segment ends below the simulated thrust reduction (~1,450 ft), so
    the truth (60 t, η 0.96) is inside ±2σ, η inside its prior's band and the cloud not
    collapsed. Measured over seeds 0–9: covered 10 of 10 with numpy's AVX2 kernels and
    without them, no collapse, mean |error| 3.7 / 3.0 %."""
    flight, wind = sample
    run = prepare_mass_run(flight, MassSettings(particles=TAB_PARTICLES))
    low, high = run.params.eta_bounds(np.array([60_000.0]), widened=True)
    covered, collapsed, inside = 0, 0, 0
    for seed in range(10):
        e = estimate_mass(flight, MassSettings(particles=TAB_PARTICLES, seed=seed),
                          wind_profile=wind)
        assert e.segment_choice == "takeoff" and e.truth_mass_kg == 60_000.0
        covered += abs(e.mass_kg - e.truth_mass_kg) <= 2 * e.mass_std_kg
        collapsed += e.collapsed
        inside += bool(low[0] <= e.eta <= high)
    assert covered >= 8 and collapsed == 0 and inside == 10, (covered, collapsed, inside)
