"""The Mass tab's defaults give a trustworthy answer on every bundled file with a truth: ±2σ
covers the recorded or simulated mass in most seeds, and the cloud does not collapse."""

from __future__ import annotations

import pytest

from core import load_flight
from core.mass import MassSettings, estimate_mass
from core.wind import estimate_wind
from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, done, tab, wait_for
from viz_app.server.serve import build_app
from viz_app.shared.app_data import TAB_PARTICLES

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo


@pytest.mark.parametrize("name, least", [
    # measured over seeds 0–9 with numpy's AVX2 kernels and without them: covered 10 / 10,
    # 9 / 10 and 10 / 10 of 10 (mean |error| 1.3 / 0.9, 3.0 / 2.5, 0.6 / 0.6 %), none collapsed
    ("sample.csv", 9), ("climb_fuelflow_a320.csv", 8), ("climb_qar_a320.csv", 9)])
def test_the_tab_default_covers_the_truth_in_most_seeds(name: str, least: int) -> None:
    flight = load_flight(SAMPLES / name)
    wind = estimate_wind(flight)
    covered = 0
    for seed in range(10):
        e = estimate_mass(flight, MassSettings(particles=TAB_PARTICLES, seed=seed),
                          wind_profile=wind)
        assert e.truth_mass_kg is not None and not e.collapsed, (seed, e.collapse)
        covered += abs(e.mass_kg - e.truth_mass_kg) <= 2 * e.mass_std_kg
    assert covered >= least, covered


def test_a_new_tab_on_the_sample_opens_with_that_answer() -> None:
    """The Mass tab with every default (no --particles): the run the core test checks."""
    args = args_for(SAMPLES / "sample.csv")
    del args.particles  # as `viz-app --flight sample.csv` without --particles
    app = build_app(args)
    try:
        with tab(app) as s:
            wait_for(lambda: done(s) and s.mass.runner.run is not None, 120)
            m = s.mass
            assert m.settings.particles == TAB_PARTICLES == 100_000 and m.settings.seed == 0
            last, truth = m.runner.snapshots[-1], m.runner.truth
            assert truth is not None and truth["mass_kg"] == 60_000.0
            assert abs(last.mass_mean_kg - 60_000.0) <= 2 * last.mass_std_kg
            status = str(m.controls.status.content)
            assert "Takeoff segment" in status and "collapsed" not in status
    finally:
        app.stop()
