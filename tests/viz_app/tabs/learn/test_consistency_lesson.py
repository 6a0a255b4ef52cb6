"""The consistency lesson and its questions, answered by the core."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import replace

import pytest

from core.flight import load_flight
from core.mass.estimate import estimate_mass
from core.mass.simulate import simulate_climb
from core.wind.estimate import estimate_wind
from tests.viz_app.conftest import FIRST_50S
from viz_app.tabs.learn.lessons.consistency import consistency_lesson, consistency_questions

MATH = re.compile(r"<math\b.*?</math>", re.S)


def test_lesson_shows_the_current_numbers(schiphol_wind, snapshots) -> None:
    md = consistency_lesson(schiphol_wind, schiphol_wind.t0 + 1800.0, snapshots,
                            model="n3")
    for m in MATH.findall(md):
        ET.fromstring(m)  # well-formed MathML
    c = schiphol_wind.consistency()
    assert f"NIS/m = **{c['speed'].nis_mean:.2f}**" in md
    assert f"{schiphol_wind.log_likelihood:,.1f}" in md
    total = sum(s.consistency.log_evidence for s in snapshots)
    assert f"log evidence **{total:,.1f}**" in md
    assert "not available" in consistency_lesson()  # nothing run yet: a note, no crash


def test_r_halved_question_is_answered_by_the_core(schiphol_flight, schiphol_wind) -> None:
    q = consistency_questions()[0]
    s = schiphol_wind.settings
    halved = estimate_wind(schiphol_flight, replace(s, r_alt=s.r_alt / 2, alpha=s.alpha / 2))
    before, after = schiphol_wind.consistency(), halved.consistency()
    up = all(after[k].nis_mean > before[k].nis_mean for k in before)
    down = all(after[k].nis_mean < before[k].nis_mean for k in before)
    assert q.choices[q.answer] == ("Up" if up else "Down" if down else "It stays the same")


@pytest.mark.montecarlo  # an outcome over seeds: `make test-cpu` reruns it
def test_mass_questions_are_answered_by_the_core(climb, tmp_path) -> None:
    narrow_q, evidence_q = consistency_questions()[1:]
    kw = dict(target="5ab737", segment=FIRST_50S, particles=1000, seed=0)
    narrow = estimate_mass(climb, noise_model="n1", **kw)  # the climb has n3's noise
    share = narrow.predictive_inside_95
    expected = ("About 95 %" if 0.9 <= share <= 0.99 else "Nearly all" if share > 0.99
                else "Far fewer than 95 %")
    assert narrow_q.choices[narrow_q.answer] == expected
    path = tmp_path / "n2.csv"
    simulate_climb("B737", 61_000.0, 0.97, noise="n2", seed=8, duration_s=50).drop(
        columns=["nacp", "nacv"]).to_csv(path, index=False)
    picked = estimate_mass(load_flight(path), noise_model="evidence", **kw).noise_model
    assert evidence_q.choices[evidence_q.answer].startswith(picked)
