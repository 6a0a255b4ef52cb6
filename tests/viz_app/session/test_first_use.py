"""What a class stumbled on, headless: the lesson at a second without reports, controls that
cannot act disabled with the reason, the type picked in the app, the time plots' fixed x
range, the Share button off unless asked."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SAMPLES, SCHIPHOL
from tests.viz_app.conftest import args_for, tab, wait_for
from viz_app.server.serve import App, add_serve_arguments, build_app
from viz_app.tabs.learn.lessons.wind import NO_OBS
from viz_app.tabs.mass.choice import NO_TYPE


@pytest.fixture(scope="module")
def hour() -> Iterator[App]:
    app = build_app(args_for(SCHIPHOL, target="4851b3", particles=1000))
    yield app
    app.stop()


def test_lesson_at_a_second_without_reports_says_so(hour: App) -> None:
    with tab(hour) as s:
        run = s.wind.estimate.runs["speed"]
        gaps = np.setdiff1d(np.arange(run.k_steps[0], run.k_steps[-1]), run.k_steps)
        assert gaps.size, "the hour has seconds without reports"
        k = int(gaps[0])
        s.playback.seek(s.wind.estimate.t0 + k - hour.data.t_start)
        s.learn.controls.stage.value = "wind: S and K"
        text = s.learn.controls.text.content
        assert f"Second k = {k} " in text and NO_OBS in text
        k_data = int(run.k_steps[0])  # a second with reports shows them, not the note
        s.playback.seek(s.wind.estimate.t0 + k_data - hour.data.t_start)
        text = s.learn.controls.text.content
        assert f"Second k = {k_data} " in text and NO_OBS not in text


def test_mass_controls_wait_for_a_type_with_the_reason(hour: App) -> None:
    with tab(hour) as s:
        m, c = s.mass, s.mass.controls
        assert m.choice.aircraft.value == NO_TYPE  # the hour's file gives no typecode
        assert not m.available and m.runner.generation == 0
        assert all(h.disabled for h in (*c.inputs, c.reset, c.goto_climb))
        assert "Aircraft type" in c.status.content and "4851b3" in c.status.content
        assert not m.choice.aircraft.disabled and not m.choice.target.disabled


def test_type_picked_in_the_app_runs_the_filter(hour: App) -> None:
    with tab(hour) as s:
        m = s.mass
        m.choice.aircraft.value = "A320"
        assert m.available and m.runner.generation == 2  # the old run stopped, one started
        # the status follows the runner's news, which lands just after each snapshot
        wait_for(lambda: len(m.runner.snapshots) > 3 and "A320" in m.controls.status.content,
                 timeout=60)
        assert m.runner.params.perf.typecode == "A320"
        assert not m.controls.noise.disabled
        m.choice.aircraft.value = "not a type"  # forged: refused, the run goes on
        assert m.runner.generation == 2 and m.runner.aircraft == "A320"


def test_kernel_sigma_off_under_liu_west(climb_file: Path) -> None:
    app = build_app(args_for(climb_file, aircraft="A320", particles=1000))
    try:
        with tab(app) as s:
            m, c = s.mass, s.mass.controls
            assert m.settings.kernel == "liu-west"
            assert c.kernel_sigma.disabled and c.kernel_note.visible
            g = m.runner.generation
            c.kernel_sigma.value = 500.0  # a forged change under Liu–West: it acts on nothing
            assert m.runner.generation == g and m.settings.sigma_kernel_mass_kg is None
            c.kernel.value = "paper"
            assert not c.kernel_sigma.disabled and not c.kernel_note.visible
            c.kernel_sigma.value = 500.0
            assert m.runner.generation == g + 2 and m.settings.sigma_kernel_mass_kg == 500.0
    finally:
        app.stop()


def test_time_plots_have_the_files_span_as_fixed_x_range(hour: App) -> None:
    with tab(hour) as s:
        span_min = hour.data.duration_s / 60.0
        p = s.wind.panel
        for plot in (p.sigma, p.fig12):
            x = plot.scales["x"]
            assert x["auto"] is False and x["range"] == (0.0, span_min)
            assert 0.0 <= np.nanmin(plot.data[0]) and np.nanmax(plot.data[0]) <= span_min
        assert np.nanmax(p.sigma.data[0]) > 0.9 * span_min  # the data fill the span
        s.mass.choice.aircraft.value = "A320"
        wait_for(lambda: s.mass.runner.done, timeout=90)
        seg = s.mass.runner.segment
        mp = s.mass.panel
        for plot in (mp.mass_plot, mp.eta_plot, mp.ess_plot):
            assert plot.scales["x"]["range"] == (0.0, seg[1] - seg[0])
            assert 0.0 <= plot.data[0].min() and plot.data[0].max() <= seg[1] - seg[0]


def test_share_button_only_when_asked(monkeypatch: pytest.MonkeyPatch) -> None:
    import argparse

    import viser

    parser = argparse.ArgumentParser()
    add_serve_arguments(parser)
    assert parser.parse_args(["--flight", "x.csv"]).share is False
    assert parser.parse_args(["--flight", "x.csv", "--share"]).share is True
    asked: list[bool] = []
    original = viser.GuiApi.configure_theme

    def record(self, **kw):  # what the app asks viser for
        asked.append(kw.get("show_share_button", True))
        return original(self, **kw)

    monkeypatch.setattr(viser.GuiApi, "configure_theme", record)
    for share in (False, True):
        app = build_app(args_for(SAMPLES / "climb_BAW3AK_LFBO.csv", share=share))
        app.stop()
    assert asked == [False, True]


def test_scene_legend_matches_the_scene(hour: App) -> None:
    from viz_app.scene.geometry import altitude_rgb
    from viz_app.scene.terminal import OWN_RGB

    with tab(hour) as s:
        html = s.legend.content
        r, g, b = altitude_rgb(np.array([4000.0]))[0]
        assert f"rgb({r},{g},{b})" in html and "4,000 ft" in html
        assert "rgb({},{},{})".format(*OWN_RGB) in html
        assert "<i>to</i>" in html and "<i>from</i>" in html and "Start here" in html


def test_tour_first_steps_move_the_controls(hour: App) -> None:
    from tests.viz_app.conftest import click

    with tab(hour) as s:
        t = s.tour
        assert t.step == 0 and t.back.disabled and "1/" in t.text.content
        click(t.next)
        assert t.step == 1 and s.playback.playing and s.playback.speed == 60.0
        click(t.next)  # paused at the second of the largest update, Learn on building C
        assert not s.playback.playing and s.learn.controls.stage.value == "wind: building C"
        snap = s.wind.snapshot(s.now)
        assert len(snap.y) > 0  # a second with reports
        moved = np.abs(np.asarray(snap.x) - np.asarray(snap.x_prior)).max()
        assert moved > 0.5  # m/s: the update is visible
        assert "observation at" in s.learn.controls.text.content
        reruns = s.wind.reruns
        click(t.next)
        assert s.wind.settings.alpha == 3.0 and s.wind.reruns == reruns + 1
        assert t.next.disabled
        click(t.back)
        assert t.step == 2
