"""Consistency panels, A/B compare and the consistency lesson against a real (headless) viser
server, with the core run independently as the oracle."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2

from core.flight import load_flight
from core.mass.estimate import estimate_mass, prepare_mass_run, run_prepared
from core.mass.filter import FilterParams, run_mass_filter
from core.mass.noise import NOISE_MODELS
from core.mass.performance import performance
from core.mass.segment import climb_segment
from core.mass.simulate import simulate_climb
from core.mass.window import SegmentWindow
from core.wind.estimate import WindSettings, estimate_wind
from viz_app.lessons.consistency import consistency_lesson, consistency_questions
from viz_app.panels.compare import ComparePanel, score_rows
from viz_app.panels.consistency import (
    MassConsistencyPanel,
    WindConsistencyPanel,
    evidence_figure,
    mass_consistency_history,
)

MATH = re.compile(r"<math\b.*?</math>", re.S)

FIRST_50S = SegmentWindow(0, 50, relative=True)  # the first 50 s of the climb


@pytest.fixture(scope="module")
def schiphol_wind(schiphol_flight):
    return estimate_wind(schiphol_flight)


@pytest.fixture(scope="module")
def climb(tmp_path_factory: pytest.TempPathFactory):
    """A simulated B737 climb with n3 noise, NACp/NACv columns removed."""
    path = Path(tmp_path_factory.mktemp("climb")) / "climb.csv"
    frame = simulate_climb("B737", 58_000.0, 0.95, noise="n3", seed=4, duration_s=50)
    frame.drop(columns=["nacp", "nacv"]).to_csv(path, index=False)
    return load_flight(path)


@pytest.fixture(scope="module")
def snapshots(climb):
    seg = climb_segment(climb, "5ab737", segment=FIRST_50S)
    params = FilterParams(perf=performance("B737"), noise=NOISE_MODELS["n3"], particles=1500,
                          display_max=500)
    return list(run_mass_filter(seg.observations, params, seed=2))


def test_wind_panel_draws_the_cores_nis_and_band(server, schiphol_wind) -> None:
    panel = WindConsistencyPanel(server.gui)
    panel.set_estimate(schiphol_wind, schiphol_wind.t0 + 1800.0)
    inn = schiphol_wind.runs["speed"].innovations()
    data = panel.nis.data
    m = inn.m.astype(float)
    assert np.allclose(data[0], inn.k / 60.0)
    assert np.allclose(data[1], np.maximum(chi2.ppf(0.025, inn.m) / m, 1e-4))  # scipy oracle
    assert np.allclose(data[2], chi2.ppf(0.975, inn.m) / m)
    assert np.allclose(data[3], np.maximum(inn.nis / m, 1e-4))
    labels = [s["label"] for s in panel.nis.series]
    assert labels[3:5] == ["speed NIS/m", "direction NIS/m"] and len(data) == len(labels)
    text = panel.numbers.content
    assert f"{schiphol_wind.log_likelihood:,.1f}" in text
    c = schiphol_wind.consistency()["speed"]
    assert f"| speed | {c.nis_mean:.2f} | {100 * c.nis_inside_95:.0f} % |" in text
    panel.tuning(0.4, "fitting…")
    assert panel.tune.disabled and panel.tune_progress.visible
    panel.tuning(None, "done")
    assert not panel.tune.disabled and not panel.tune_progress.visible


def test_mass_panel_reads_the_snapshots_evidence(server, snapshots) -> None:
    panel = MassConsistencyPanel(server.gui)
    panel.show(snapshots, len(snapshots) - 1)
    _t, ev = panel.evidence_plot.data
    total = sum(s.consistency.log_evidence for s in snapshots)
    assert ev[0] == 0.0 and ev[-1] == pytest.approx(total)
    cov = panel.coverage_plot.data
    seen = sum(s.consistency.observed for s in snapshots)
    inside = sum(s.consistency.inside for s in snapshots)
    assert cov[2][-1] == pytest.approx(inside / seen)
    assert np.isnan(cov[1][0])  # the initial cloud is not weighed
    h = mass_consistency_history(snapshots, 10)
    assert h["t"].size == 11


def test_evidence_bars_put_the_best_at_zero(server, climb) -> None:
    est = estimate_mass(climb, target="5ab737", segment=FIRST_50S, particles=1500,
                        noise_model="evidence")
    fig = evidence_figure(est.evidence, est.noise_model)
    gap = np.asarray(fig.data[0].x)
    ev = np.array([est.evidence[n]["log_evidence"] for n in est.evidence])
    assert np.allclose(gap, ev.max() - ev + 1.0)
    assert est.noise_model == "n3" and f"{est.noise_model} ★" in fig.data[0].y
    panel = MassConsistencyPanel(server.gui)
    panel.show_models(est.evidence, est.noise_model)
    assert panel.models_plot.visible and "Highest: **n3**" in panel.models_status.content


def test_compare_runs_both_sides_with_the_same_seed(server, climb, schiphol_flight,
                                                    schiphol_wind) -> None:
    calls = []

    def run_mass(settings, wind, progress):
        calls.append(settings)
        run = prepare_mass_run(climb, target="5ab737", segment=FIRST_50S, **settings)
        return run_prepared(run, progress)

    panel = ComparePanel(server.gui, run_mass)
    a_mass = {"noise_model": "n3", "particles": 800, "seed": 3}
    panel.pin_a(schiphol_wind, schiphol_wind.settings, a_mass)
    assert panel.wait(120)
    b_settings = WindSettings(r_alt=12.5, alpha=0.25)
    b_wind = estimate_wind(schiphol_flight, b_settings)
    panel.set_b(b_wind, b_settings, {"noise_model": "n1", "particles": 800, "seed": 9})
    assert panel.wait(120)
    assert calls == [a_mass, {"noise_model": "n1", "particles": 800, "seed": 3}]  # A's seed
    a, b = panel.a, panel.b
    oracle = estimate_mass(climb, target="5ab737", segment=FIRST_50S, noise_model="n1",
                           particles=800, seed=3)
    assert b.mass.mass_kg == oracle.mass_kg and b.mass.log_evidence == oracle.log_evidence
    rows = {name: (va, vb, better) for name, va, vb, better in score_rows(a, b)}
    assert rows["wind log-likelihood"][:2] == (f"{schiphol_wind.log_likelihood:,.1f}",
                                               f"{b_wind.log_likelihood:,.1f}")
    assert rows["log evidence"][2] is True  # n3 (true) beats n1 on an n3 flight
    assert "**" in panel.table.content and "seed 3" in panel.table.content
    # the overlays hold both sides: mean and ±2σ of A and B
    labels = [s["label"] for s in panel.mass.series]
    assert labels == ["t (s)", "A", "A −2σ", "A +2σ", "B", "B −2σ", "B +2σ"]
    assert len(panel.mass.bands) == 2
    assert {s["label"] for s in panel.nis.series} >= {"A speed", "B speed", "A direction"}
    profile_names = {tr.name for tr in panel.profiles.figure.data if tr.name}
    assert profile_names == {"A ±2σ", "B ±2σ"}
    # unchanged mass settings: no new run; clearing A stops the comparison
    panel.set_b(b_wind, b_settings, {"noise_model": "n1", "particles": 800, "seed": 9})
    assert panel.wait(10) and len(calls) == 2
    panel.clear_a()
    assert panel.a is None and "Nothing pinned" in panel.table.content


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
