"""The Mass tab says which segment the filter flies and why (core.mass.liftoff)."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

from core.mass import simulate_climb
from tests.conftest import SAMPLES, in_air_c550, reversed_sample
from tests.viz_app.conftest import args_for, done, tab, wait_for
from viz_app.server.serve import build_app
from viz_app.session.session import Session
from viz_app.tabs.export.formats import export_json
from viz_app.tabs.mass.panel import SUBTITLE_CHARS, clause_lines
from viz_app.tabs.mass.runner import MassRunner


def _after_run(path: Path, ready: Callable[[Session], bool], timeout_s: float = 60.0,
               particles: int = 1000) -> tuple[MassRunner, str, dict]:
    """The Mass tab on ``path`` at ``particles`` once ``ready``: its runner, its status and
    the export's ``"mass"``."""
    app = build_app(args_for(path, particles=particles))
    try:
        with tab(app) as s:
            s.mass.controls.particles.value = str(particles)
            wait_for(lambda: ready(s), timeout_s)
            status = str(s.mass.controls.status.content)
            return s.mass.runner, status, json.loads(export_json(s.state()))["mass"]
    finally:
        app.stop()


def _status_after_run(path: Path, particles: int = 1000) -> str:
    return _after_run(path, lambda s: done(s) and s.mass.runner.run is not None,
                      particles=particles)[1]


def test_the_sample_says_take_off_and_its_evidence() -> None:
    runner, status, _ = _after_run(SAMPLES / "sample.csv",
                                   lambda s: done(s) and s.mass.runner.run is not None,
                                   particles=10_000)
    assert "Takeoff segment: lowest report" in status and "EHAM" in status
    assert status.endswith("lift-off")
    # the step the status names is the last of the panel's "Step k of n" (step 0: the prior)
    steps = len(runner.snapshots) - 1
    assert f"): step {steps}, m = " in status


def test_too_few_particles_for_the_segment_are_named() -> None:
    """1,000 particles on the sample's 16-s take-off: Σ 1/ESS about 0.2 (0.19-0.25 on seeds
    0-5; ±2σ covered the truth on 15 of seeds 0-19), so the status says the cloud is too small
    and how many particles would do."""
    status = _status_after_run(SAMPLES / "sample.csv")
    assert "ESS" in status and "of 1,000" in status
    assert "Warning, collapsed cloud: too few particles for this segment (Σ 1/ESS" in status
    assert re.search(r"use [\d,]+ or more", status), status


def test_a_climb_first_seen_in_the_air_says_why_it_is_not_a_take_off(tmp_path: Path) -> None:
    frame = simulate_climb("A320", 66000.0, 0.97, duration_s=90, start_alt_ft=2000.0,
                           start_tas_kt=200.0, hold="speed")
    frame.to_csv(tmp_path / "air.csv", index=False)
    status = _status_after_run(tmp_path / "air.csv")
    assert "Longest segment: lowest report" in status and "not a lift-off" in status


def test_the_answer_of_a_climb_first_seen_in_the_air_is_drawn_on_the_cloud(
        tmp_path: Path) -> None:
    frame = simulate_climb("A320", 66000.0, 0.97, duration_s=90, start_alt_ft=2000.0,
                           start_tas_kt=200.0, hold="speed")
    frame.to_csv(tmp_path / "air.csv", index=False)
    app = build_app(args_for(tmp_path / "air.csv", particles=1000))
    try:
        with tab(app) as s:
            s.mass.controls.particles.value = "1000"
            r = s.mass.runner
            wait_for(lambda: done(s) and r.answer() is not None
                     and any(str(t.name).startswith("answer")
                             for t in s.mass.panel.cloud_plot.figure.data), 60)
            post = r.answer()
            mark = next(t for t in s.mass.panel.cloud_plot.figure.data
                        if str(t.name).startswith("answer"))
            assert mark.x[0] == post.mass_kg and mark.y[0] == post.eta_mean
            assert mark.error_x.array[0] == 2.0 * post.mass_std_kg
            assert "**Answer: m = " in str(s.mass.controls.status.content)
    finally:
        app.stop()


def test_the_plots_wait_hidden_until_the_type_is_picked(tmp_path: Path) -> None:
    frame = simulate_climb("A320", 66000.0, 0.97, duration_s=60)
    frame.drop(columns="typecode").to_csv(tmp_path / "untyped.csv", index=False)
    app = build_app(args_for(tmp_path / "untyped.csv", particles=1000))
    try:
        with tab(app) as s:
            p = s.mass.panel
            plots = (p.cloud_plot, p.mass_plot, p.eta_plot, p.ess_plot)
            assert not s.mass.available and not any(h.visible for h in plots)
            assert "Mass filter waits" in str(s.mass.controls.status.content)
            s.mass.choice.aircraft.value = "A320"
            assert s.mass.available and all(h.visible for h in plots)
    finally:
        app.stop()


def test_a_collapsed_cloud_is_named_in_the_status_and_the_cloud(tmp_path: Path) -> None:
    """n1 on an n2 recording at 1,000 particles: the weights rest on one or two particles at
    every one of the last 10 steps (5 of 5 seeds measured)."""
    frame = simulate_climb("A320", 65000.0, 0.96, noise="n2", seed=3, duration_s=60,
                           wind=(5.0, -3.0))
    frame.to_csv(tmp_path / "c.csv", index=False)
    app = build_app(args_for(tmp_path / "c.csv", particles=1000))
    try:
        with tab(app) as s:
            s.mass.controls.particles.value = "1000"
            wait_for(lambda: done(s), 60)
            s.mass.controls.noise.value = "n1"
            wait_for(lambda: done(s) and s.mass.runner.settings.noise_model == "n1", 60)
            status = str(s.mass.controls.status.content)
            assert "Warning, collapsed cloud: ESS" in status and "more particles" in status
            title = s.mass.panel.cloud_plot.figure.layout.title.text
            assert ": collapsed" in title
            # and how few ancestors the shown particles descend from (the snapshot's own)
            shown = s.mass.snapshot_shown()
            k = int(re.search(r"([\d,]+) ancestors", title)[1].replace(",", ""))
            assert shown is not None and k == np.unique(shown.ancestors).size
            assert k < 0.2 * shown.ancestors.size
    finally:
        app.stop()


def test_a_model_that_does_not_fit_is_named_in_the_status(tmp_path: Path) -> None:
    """The sample with its altitudes reversed in time (climbs flown as descents): the status
    warns that the model does not fit and names the altitude, at 100,000 particles (36 %
    inside, the altitude 8 %; not collapsed: ESS 489)."""
    app = build_app(args_for(reversed_sample(tmp_path), particles=100_000))
    try:
        with tab(app) as s:
            wait_for(lambda: done(s) and s.mass.runner.run is not None, 120)
            status = str(s.mass.controls.status.content)
            assert "Warning, the model does not fit its data" in status, status
            assert "% inside, altitude " in status and "the noise model" in status
    finally:
        app.stop()


def test_the_n1_preset_says_what_its_note_says() -> None:
    """n1 on the sample at the tab's 100,000 particles (the preset "n1: the particle cloud
    collapses"): the status warns, that the model does not fit or that the cloud collapsed
    (seeds 0, 2, 3 measured: 58-60 % inside; seed 1: ESS under 20 in 6 of the last 10 steps)."""
    app = build_app(args_for(SAMPLES / "sample.csv", particles=100_000))
    try:
        with tab(app) as s:
            wait_for(lambda: done(s), 120)
            s.mass.controls.noise.value = "n1"
            wait_for(lambda: done(s) and s.mass.runner.settings.noise_model == "n1", 120)
            status = str(s.mass.controls.status.content)
            assert ("Warning, the model does not fit its data" in status
                    or "Warning, collapsed cloud" in status), status
    finally:
        app.stop()


def test_the_cloud_subtitle_breaks_between_clauses() -> None:
    """At 1366 × 768 the panel holds about 64 characters a line: the subtitle is packed into
    such lines, breaking only between clauses."""
    text = ("2,000 of 100,000 shown, ESS 71,795, 19,990 ancestors; 697 outside the axes, drawn "
            "at the edge (▲); colour: weight; grey: the density of all")
    lines = clause_lines(text, SUBTITLE_CHARS)
    assert "; ".join(lines) == text and len(lines) == 3
    assert all(len(line) <= SUBTITLE_CHARS for line in lines)
    assert lines[0].endswith("19,990 ancestors")
    assert clause_lines("one clause far longer than the width", 10) == [
        "one clause far longer than the width"]


def test_the_sample_take_off_says_it_does_not_separate_m_and_eta() -> None:
    """Once the run is done, the segment posterior is computed for the note (not only when its
    box is ticked), and the status names the ridge."""
    def noted(s: Session) -> bool:
        return done(s) and s.mass.runner.posterior is not None \
            and "does not separate" in str(s.mass.controls.status.content)

    status = _after_run(SAMPLES / "sample.csv", noted, timeout_s=70.0, particles=10_000)[1]
    assert "Note:** the 16-s segment does not separate m and η" in status
    assert "the dashed ridge" in status


def test_a_climb_first_seen_in_the_air_says_the_posterior_answers(tmp_path: Path) -> None:
    """Once the run is done the status gives the segment posterior's answer first, and says
    the cloud is the particle filter's; from a lift-off it does not."""
    def answered(s: Session) -> bool:  # and the whole climb's was asked (one piece)
        r = s.mass.runner
        return done(s) and r.posterior is not None \
            and (r.climb is not None or r.climb_note.startswith("no ")) \
            and "**Answer" in str(s.mass.controls.status.content)

    r, status, exported = _after_run(in_air_c550(tmp_path, 90, seed=0), answered)
    post = r.posterior
    assert status.startswith(f"**Answer: m = {post.mass_kg:,.0f} ± {post.mass_std_kg:,.0f} kg")
    assert exported["answered_by"] == "segment posterior"  # the export says so too
    assert exported["mass_kg"] == post.mass_kg != exported["particle_filter"]["mass_kg"]
    assert "(segment posterior)" in status and "Particle filter (the cloud): " in status
    assert "not a lift-off" in status  # why: the segment's reason follows
    assert "**Answer" not in _status_after_run(SAMPLES / "sample.csv")


def test_a_climb_first_seen_in_the_air_whose_pieces_agree_is_answered_by_the_whole_climb(
        tmp_path: Path) -> None:
    """Six minutes of climb flown with openap's engine (three pieces that agree): once the run
    is done the tab computes the whole climb's posterior, and the status and the export give
    its answer, at the climb's first report; the segment's ridge note is not shown."""
    r, status, exported = _after_run(
        in_air_c550(tmp_path, 370, fuel_burn=True),
        lambda s: done(s) and s.mass.runner.climb is not None
        and "whole climb at" in str(s.mass.controls.status.content), 100.0)
    climb = r.climb
    assert climb.answers and len(climb.pieces) == 3
    assert status.startswith(f"**Answer: m = {climb.mass_kg:,.0f} ± "
                             f"{climb.mass_std_kg:,.0f} kg")
    assert "(whole climb at " in status and " UTC: 3 pieces agree)" in status
    assert "does not separate" not in status
    assert exported["answered_by"] == "whole climb posterior"
    assert exported["mass_kg"] == climb.mass_kg != exported["particle_filter"]["mass_kg"]
    assert exported["mass_at_unix_s"] == climb.t_ref
    assert abs(climb.mass_kg - 6300.0) <= 2.0 * climb.mass_std_kg


def test_a_posterior_that_cannot_answer_is_said_and_the_filter_answers(tmp_path: Path,
                                                                     monkeypatch) -> None:
    in_air_c550(tmp_path, 90, seed=0)

    def fails(*_args, **_kw):
        raise ValueError("the segment's likelihood is not finite at any (m, η)")

    monkeypatch.setattr("viz_app.tabs.mass.runner.segment_posterior", fails)
    app = build_app(args_for(tmp_path / "air.csv", particles=1000))
    try:
        with tab(app) as s:
            s.mass.controls.particles.value = "1000"
            wait_for(lambda: done(s) and s.mass.runner.answer_failed(), 60)
            status = str(s.mass.status())
    finally:
        app.stop()
    assert status.startswith("Target **")  # the filter's line first, as from a lift-off
    assert "**Note:** no segment posterior: the segment's likelihood is not finite" in status
    assert "**Answer" not in status and "the particle filter answers." in status
