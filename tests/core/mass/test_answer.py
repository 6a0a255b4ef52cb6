"""Which estimate answers (core.mass.answer): the particle filter on the take-off segment, the
segment posterior on climbs first seen in the air, the filter's answer kept beside it."""

from __future__ import annotations

from pathlib import Path

import pytest

from core import load_flight
from core.mass import (
    FILTER,
    POSTERIOR,
    MassSettings,
    answered_by_posterior,
    answerer,
    prepare_mass_run,
    run_prepared,
    segment_posterior,
    simulate_climb,
)
from core.mass.settings import ParameterError


def test_the_rule() -> None:
    assert answerer("auto", "takeoff") == FILTER
    assert answerer("auto", "longest") == POSTERIOR
    assert answerer("filter", "longest") == FILTER and answerer("posterior", "takeoff") == POSTERIOR
    with pytest.raises(ValueError, match="unknown answer"):
        answerer("best", "longest")
    with pytest.raises(ParameterError, match="unknown answer"):
        MassSettings(answer="best")


@pytest.mark.parametrize("typecode, mass, eta, alt_ft, tas_kt", [
    ("B737", 64000.0, 0.99, 2000.0, 220.0),  # heavy, η near the top of its band
    ("A320", 58000.0, 0.93, 2800.0, 210.0),
    ("C550", 6500.0, 0.99, 1800.0, 170.0),  # the Citation at 95 % of its OEW–MTOW: light
])
def test_climbs_first_seen_in_the_air_are_answered_by_the_covering_posterior(
        tmp_path: Path, typecode: str, mass: float, eta: float, alt_ft: float,
        tas_kt: float) -> None:
    """openap-physics climbs first seen in the air, masses toward the top of OEW–MTOW where the
    filter's kernel pulls the answer furthest to the prior's middle: the posterior that answers
    covers the truth, and sits no further from it than the filter."""
    frame = simulate_climb(typecode, mass, eta, noise="n2", seed=5, duration_s=150,
                           start_alt_ft=alt_ft, start_tas_kt=tas_kt, hold="speed", dT_k=15.0,
                           temperature_column=True)
    frame.to_csv(tmp_path / "c.csv", index=False)
    run = prepare_mass_run(load_flight(tmp_path / "c.csv"), particles=20_000)
    assert run.segment_choice == "longest"
    assert answerer(run.settings.answer, run.segment_choice) == POSTERIOR
    est = run_prepared(run)
    post = segment_posterior(run.segment.observations, run.params)
    answer = answered_by_posterior(est, post, "no lift-off")
    truth = run.segment.truth_mass_kg
    assert abs(answer.mass_kg - truth) <= 2.0 * answer.mass_std_kg
    assert abs(answer.mass_kg - truth) <= abs(est.mass_kg - truth) + 0.01 * truth
    assert answer.filter_answer is not None and answer.filter_answer.mass_kg == est.mass_kg
    j = answer.to_json()
    assert j["answered_by"] == POSTERIOR and j["mass_kg"] == post.mass_kg
    assert j["particle_filter"]["mass_kg"] == est.mass_kg  # type: ignore[index]
    assert est.to_json()["answered_by"] == FILTER and "particle_filter" not in est.to_json()
