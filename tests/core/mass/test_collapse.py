"""A collapsed cloud is named as such (core.mass.collapse), and the tab's default answer on
the bundled sample is an honest one: covered, inside its prior's band, not collapsed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core import load_flight
from core.mass import MassSettings, estimate_mass, prepare_mass_run, simulate_climb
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
    assert not collapse_of([], 10).collapsed and collapse_of([], 10).note() == ""


def test_the_depletion_rule_by_hand() -> None:
    """D = Σ 1/ESS over the steps (module docstring): 30 steps at ESS 500 give 0.06, at ESS
    250 0.12; four passes through 3 particles (4/3) collapse a run whose end looks healthy."""
    ok = collapse_of([500.0] * 30, 1000)
    assert not ok.collapsed and ok.depletion == pytest.approx(0.06) and ok.note() == ""
    thin = collapse_of([250.0] * 30, 1000)
    assert thin.collapsed and not thin.few_at_end and thin.depletion == pytest.approx(0.12)
    # 1,000 × 0.12 / 0.1 = 1,200, rounded up to 2,000
    assert thin.particles_needed == 2000 and "use 2,000 particles or more" in thin.note()
    assert "Σ 1/ESS 0.12, over 0.1" in thin.note()
    middle = collapse_of([5000.0] * 20 + [3.0] * 4 + [5000.0] * 6, 10_000)
    assert middle.collapsed and not middle.few_at_end
    assert middle.depletion == pytest.approx(4 / 3 + 26 / 5000)
    assert middle.particles_needed == 200_000  # 10,000 × 1.34 / 0.1 = 134,000
    assert collapse_of([1000.0, 0.0, 1000.0], 1000).collapsed  # an ESS of 0, counted as 1
    assert collapse_of([1000.0] + [99.0] * 10, 1000).to_json()["particles_needed"] == 2000


@pytest.fixture(scope="module")
def in_air_b737(tmp_path_factory):
    """A B737 climb flown with openap's physics, first seen at 2,000 ft (58 t, η 0.95, 220 kt
    held): the automatic segment is its longest 119-s piece."""
    path = tmp_path_factory.mktemp("air") / "b737.csv"
    simulate_climb("B737", 58_000.0, 0.95, seed=5, duration_s=300, start_alt_ft=2000.0,
                   start_tas_kt=220.0, hold="speed").to_csv(path, index=False)
    return load_flight(path)


def test_a_cloud_too_small_for_its_segment_is_named(in_air_b737) -> None:
    """At 1,000 particles the 119-s segment's answers lie tonnes from the truth with a ± of tens
    to hundreds of kg (seeds 0-5 measured: |error| 5-531 σ, Σ 1/ESS 1.3-1.7, ESS 90-150 at the
    end, so the first rule does not see it); the second rule calls every one collapsed. At 100,000
    particles (Σ 1/ESS 0.020-0.025) none is named and ±2σ covers (|error| ≤ 1.1 σ)."""
    missed = 0
    for seed in range(3):
        e = estimate_mass(in_air_b737, MassSettings(particles=1000, seed=seed))
        assert e.segment_choice == "longest" and e.collapse is not None
        assert e.collapsed and not e.collapse.few_at_end, e.collapse
        # the note, or the misfit's where the predictive coverage fails too (it comes first)
        assert "particles" in e.warning() and e.to_json()["collapse"]["collapsed"] is True
        assert e.converged_after_s is None and e.collapse.particles_needed >= 10_000
        missed += abs(e.mass_kg - 58_000.0) > 2 * e.mass_std_kg
    assert missed >= 2  # what the rule is for
    for seed in range(2):
        e = estimate_mass(in_air_b737, MassSettings(particles=100_000, seed=seed))
        assert not e.collapsed and e.collapse is not None and e.collapse.depletion < 0.05
        assert abs(e.mass_kg - 58_000.0) <= 2 * e.mass_std_kg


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
