"""A tour per kind of file: a terminal area gets the wind profile's tour, a single climb the
mass filter's, each step moving the controls as its text says (the tab a step asks the
browser to show: ``ActiveTab.wanted``; the browser test sees it shown)."""

from __future__ import annotations

from pathlib import Path

from tests.viz_app.conftest import args_for, tab, wait_for
from viz_app.server.serve import App, build_app
from viz_app.session.tour import CLIMB_STEPS, STEPS


def test_a_terminal_area_gets_the_wind_tour(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        assert s.tour.steps is STEPS and "terminal area" in s.tour.text.content


def test_a_single_climb_gets_the_mass_tour(climb_file: Path) -> None:
    app = build_app(args_for(climb_file, aircraft="A320", particles=1000))
    try:
        with tab(app) as s:
            t = s.tour
            assert t.steps is CLIMB_STEPS and "One climb" in t.text.content
            with s.lock:
                t.go(0)
            assert s.tools is not None and s.tools.tab.wanted == "Mass"
            with s.lock:
                t.go(1)  # from the segment's start, playing
            start = s.climb_start()
            assert start is not None and s.playback.playing
            assert abs(s.playback.time_s - start) < 5 and s.tools.tab.wanted == "Mass"
            with s.lock:
                t.go(2)
            assert not s.playback.playing and s.learn.controls.stage.value == "mass: weight"
            assert s.tools.tab.wanted == "Learn"
            g = s.mass.runner.generation
            with s.lock:
                t.go(3)
            assert s.mass.settings.noise_model == "n1" and s.tools.tab.wanted == "Mass"
            wait_for(lambda: s.mass.runner.generation == g + 1)  # one new run
            assert t.next.disabled and not t.back.disabled
    finally:
        app.stop()
