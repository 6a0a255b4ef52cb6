"""Which estimate answers (core.mass.answer): the particle filter on the take-off segment, the
segment posterior on climbs first seen in the air, or the whole climb's posterior where its
pieces agree; the filter's answer kept beside it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pandas as pd
import pytest

from core import load_flight
from core.mass import (
    CLIMB,
    FILTER,
    POSTERIOR,
    MassSettings,
    answered_by_climb,
    answered_by_posterior,
    answerer,
    climb_may_answer,
    climb_posterior,
    prepare_mass_run,
    run_prepared,
    segment_posterior,
    simulate_climb,
)
from core.mass.answer import agreement, climb_answers, climb_why
from core.mass.settings import ParameterError
from tests.conftest import SAMPLES


def test_the_rule() -> None:
    assert answerer("auto", "takeoff") == FILTER
    assert answerer("auto", "longest") == POSTERIOR
    assert answerer("filter", "longest") == FILTER and answerer("posterior", "takeoff") == POSTERIOR
    with pytest.raises(ValueError, match="unknown answer"):
        answerer("best", "longest")
    with pytest.raises(ParameterError, match="unknown answer"):
        MassSettings(answer="best")


def test_the_whole_climbs_rule() -> None:
    """p(σ_piece ≤ 0.01 | y) of a half or more and two pieces or more: the whole climb
    answers; only where ``auto`` chose a segment other than the take-off's."""
    agree = {0.005: 0.45, 0.01: 0.1, 0.02: 0.3, 0.06: 0.15}
    assert agreement(agree) == pytest.approx(0.55)
    assert climb_answers(agree, 2) and not climb_answers(agree, 1)
    assert not climb_answers({0.005: 0.3, 0.01: 0.1, 0.045: 0.6}, 5)
    assert climb_answers({0.01: 1.0}, 3) and not climb_answers({0.02: 1.0}, 3)
    assert climb_why(agree, 4) == ("no take-off segment, the climb's 4 pieces agree: "
                                   "p(σ_piece ≤ 0.01) 0.55")
    assert "4 pieces disagree: p(σ_piece ≤ 0.01) 0.00" in climb_why({0.08: 1.0}, 4)
    assert climb_may_answer("auto", "auto", "longest")
    assert not climb_may_answer("auto", "auto", "takeoff")
    assert not climb_may_answer("posterior", "auto", "longest")
    assert not climb_may_answer("auto", "longest", "longest")  # a segment asked for
    assert not climb_may_answer("auto", "auto", "longest", segment_given=True)


@pytest.mark.parametrize("typecode, mass, eta, alt_ft, tas_kt", [
    ("B737", 52000.0, 0.95, 2400.0, 230.0),
    ("A320", 70000.0, 0.99, 1600.0, 220.0),
    ("C550", 5200.0, 0.96, 2900.0, 170.0),
])
def test_openap_climbs_first_seen_in_the_air_are_answered_by_the_whole_climb(
        tmp_path: Path, typecode: str, mass: float, eta: float, alt_ft: float,
        tas_kt: float) -> None:
    """Ten minutes of climb first seen 1,500–3,000 ft up, flown with openap's engine and fuel
    flow (physics the pieces' agreement is not told of): the evidence says the pieces agree,
    so the whole climb answers, and its ±2σ covers the mass at the first report."""
    frame = simulate_climb(typecode, mass, eta, noise="n2", seed=8, duration_s=600,
                           start_alt_ft=alt_ft, start_tas_kt=tas_kt, hold="speed", dT_k=15.0,
                           temperature_column=True, fuel_burn=True)
    frame.to_csv(tmp_path / "c.csv", index=False)
    flight = load_flight(tmp_path / "c.csv")
    run = prepare_mass_run(flight, particles=1000)
    assert climb_may_answer(run.settings.answer, run.settings.segment_choice,
                            run.segment_choice)
    climb = climb_posterior(flight)
    assert len(climb.pieces) >= 4 and climb.answers and climb.agreement > 0.9
    answer = answered_by_climb(run_prepared(run), climb)
    assert answer.answered_by == CLIMB and answer.mass_at == climb.t_ref
    assert answer.truth_mass_kg == climb.truth_mass_kg == pytest.approx(mass, rel=1e-3)
    assert abs(answer.mass_kg - mass) <= 2.0 * answer.mass_std_kg
    j = answer.to_json()
    assert j["answered_by"] == CLIMB and j["mass_at_unix_s"] == climb.t_ref


@pytest.mark.parametrize("name", ["climb_fuelflow_a320.csv", "climb_qar_a320.csv"])
def test_recorded_climbs_first_seen_in_the_air_keep_the_segment_posterior(
        tmp_path: Path, name: str) -> None:
    """The recorded A320s with their first report 2,500 ft above lift-off: their engines' error
    against openap's changes along the climb, the pieces disagree, and the whole climb (26 %
    light on the fuelflow A320 there, outside its ±2σ) does not answer."""
    frame = pd.read_csv(SAMPLES / name)
    frame = frame[frame["altitude"] >= frame["altitude"].iloc[0] + 2500.0]
    frame.to_csv(tmp_path / name, index=False)
    climb = climb_posterior(load_flight(tmp_path / name))
    assert len(climb.pieces) >= 5
    assert climb.agreement < 0.05 and not climb.answers
    assert "disagree" in climb.why()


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
    covers the truth, and it is the same whatever the filter's seed, whose answer (kept
    beside it) moves by thousands of kg from seed to seed at 20,000 particles (B737 −0.3 …
    −7.7 t over seeds 0–4). Which of the two is nearer is a property over many climbs
    (docs/models/mass_evaluation.md), not of one seed's run: on the C550 here the filter's
    seeds are 0.4–0.9 t light, the posterior 0.8 t."""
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
    other = run_prepared(dataclasses.replace(
        run, settings=dataclasses.replace(run.settings, seed=1)))
    again = answered_by_posterior(other, post, "no lift-off")
    assert again.mass_kg == answer.mass_kg and again.mass_std_kg == answer.mass_std_kg
    assert again.filter_answer is not None and again.filter_answer.mass_kg == other.mass_kg
    assert answer.filter_answer is not None and answer.filter_answer.mass_kg == est.mass_kg
    j = answer.to_json()
    assert j["answered_by"] == POSTERIOR and j["mass_kg"] == post.mass_kg
    assert j["particle_filter"]["mass_kg"] == est.mass_kg  # type: ignore[index]
    assert est.to_json()["answered_by"] == FILTER and "particle_filter" not in est.to_json()
