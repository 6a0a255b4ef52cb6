"""What a class sees in Chromium: every time plot's x axis within the file's span (the
intermittent 0..80,000,000 axis), no tick label cut by its axis, the segment posterior ticked
in the Mass tab and drawn in its cloud, and the Mass tab on a file without a typecode: its
controls wait, with the reason, until the type is picked in the app. Screenshots of the page
and of every plot go where VIZ_APP_SCREENSHOT_DIR says (none without it)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from tests.conftest import SAMPLES, SCHIPHOL
from tests.viz_app.browser.chromium import chromium_page, wait_until
from tests.viz_app.browser.plot_probe import INIT_JS, PlotTexts, uplot_texts
from tests.viz_app.conftest import args_for
from viz_app.server.serve import App, build_app

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("browser_ok")]

SHOTS_ENV = "VIZ_APP_SCREENSHOT_DIR"
WIND_TITLES = ("√P per bin over time", "Innovation e and gain K")
MASS_TITLES = ("Mass m", "Thrust setting", "Effective sample size")


def _shots(tmp_path: Path) -> Path | None:
    """Where screenshots go; None without VIZ_APP_SCREENSHOT_DIR (a software-rendered page
    takes many seconds per picture on a loaded machine)."""
    if not os.environ.get(SHOTS_ENV):
        return None
    d = Path(os.environ[SHOTS_ENV])
    d.mkdir(parents=True, exist_ok=True)
    return d


def _drawn(page, titles: tuple[str, ...]) -> list[PlotTexts]:
    """The plots of ``titles``, once each has drawn x tick labels."""
    def ready() -> list[PlotTexts] | None:
        plots = [p for p in uplot_texts(page) if p.title.startswith(titles)]
        return plots if len(plots) == len(titles) and all(p.x_ticks() for p in plots) else None
    wait_until(ready, timeout=180, every=0.2)
    time.sleep(1.0)  # a late redraw (a rebuilt chart) must not leave a wrong range either
    return [p for p in uplot_texts(page) if p.title.startswith(titles)]


def _check_axes(plots: list[PlotTexts], span: float, unit: str) -> None:
    for p in plots:
        ticks = p.x_ticks()
        assert ticks, f"{p.title}: no x tick labels"
        assert min(ticks) >= 0 and max(ticks) <= span + 1e-9, (
            f"{p.title}: x ticks {ticks[0]:g}..{ticks[-1]:g} outside the span 0..{span:g} {unit}")
        assert not p.clipped(), f"{p.title}: tick labels cut by the canvas: {p.clipped()}"


def _plot_shots(page, shots: Path | None, name: str) -> None:
    """The page, and each plot of the open tab on its own (they lie below the fold)."""
    if shots is None:
        return
    page.screenshot(path=str(shots / f"{name}.png"), timeout=120_000)
    for kind, sel in (("uplot", ".uplot"), ("plotly", ".js-plotly-plot")):
        loc = page.locator(sel)
        for i in range(loc.count()):
            if loc.nth(i).is_visible():
                loc.nth(i).screenshot(path=str(shots / f"{name}-{kind}{i}.png"), timeout=60_000)


def _time_axes_in_span(app: App, shots: Path | None, name: str) -> None:
    with chromium_page(f"http://127.0.0.1:{app.port}", width=1366, height=768,
                       init_script=INIT_JS) as page:
        wait_until(lambda: app.sessions, timeout=180)
        (s,) = app.sessions.values()
        assert page.get_by_role("button", name="Share", exact=True).count() == 0
        _check_axes(_drawn(page, WIND_TITLES), app.data.duration_s / 60.0, "min")
        _plot_shots(page, shots, f"{name}-wind")
        page.get_by_role("tab", name="Mass", exact=True).click()
        if not s.mass.available:  # no type: the plots wait hidden, the status says why
            page.get_by_text("Mass filter waits:", exact=False).first.wait_for()
            p = s.mass.panel
            assert not any(h.visible for h in (p.cloud_plot, p.mass_plot, p.eta_plot,
                                               p.ess_plot))
            _plot_shots(page, shots, f"{name}-mass")
            return
        wait_until(lambda: s.mass.runner.done, timeout=180)
        _check_axes(_drawn(page, MASS_TITLES), s.mass.panel.span_s, "s")
        _plot_shots(page, shots, f"{name}-mass")
        if s.mass.available:  # the segment posterior, ticked in the page, drawn in the cloud
            page.get_by_text("Segment posterior (no kernel)", exact=True).click()
            wait_until(lambda: s.mass.runner.posterior is not None, timeout=180)
            page.get_by_text("magenta: segment posterior", exact=False).first.wait_for(
                timeout=60_000)
            _plot_shots(page, shots, f"{name}-mass-posterior")
            # the whole climb's ridges, ticked in the page, drawn in their own figure
            page.get_by_text("Whole climb: every piece's ridge", exact=True).click()
            r = s.mass.runner
            wait_until(lambda: r.climb is not None or r.climb_note.startswith("no "),
                       timeout=240)
            page.get_by_text("Whole climb: each piece's m–η ridge", exact=False).first.wait_for(
                timeout=60_000)
            if r.climb is not None:
                page.get_by_text("whole climb ±2σ", exact=False).first.wait_for(timeout=60_000)
            _plot_shots(page, shots, f"{name}-mass-climb")


def test_time_axes_within_the_span_on_sample(tmp_path: Path) -> None:
    # sample.csv has a mass truth: the mass panel's series change when the truth appears
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        _time_axes_in_span(app, _shots(tmp_path), "sample")
    finally:
        app.stop()


def test_time_axes_within_the_span_on_schiphol(tmp_path: Path) -> None:
    app = build_app(args_for(SCHIPHOL, target="4851b3", particles=1000))
    try:
        _time_axes_in_span(app, _shots(tmp_path), "schiphol")
    finally:
        app.stop()


def test_mass_type_picked_in_the_app(tmp_path: Path) -> None:
    app = build_app(args_for(SAMPLES / "climb_BAW3AK_LFBO.csv", particles=1000))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=1366, height=768) as page:
            wait_until(lambda: app.sessions, timeout=180)
            (s,) = app.sessions.values()
            page.get_by_role("tab", name="Mass", exact=True).click()
            # no type in the file: the controls wait and say why
            noise = page.get_by_role("combobox", name="Noise model", exact=True)
            assert noise.is_disabled()
            waits = page.get_by_text("Mass filter waits:", exact=False).first
            waits.wait_for()  # the reason, shown in the page
            assert s.mass.runner.generation == 0 and not s.mass.runner.snapshots
            time.sleep(0.1)
            page.get_by_role("combobox", name="Aircraft type", exact=True).click()
            page.get_by_role("option", name="A320", exact=True).click()
            wait_until(lambda: len(s.mass.runner.snapshots) > 5, timeout=180)
            assert s.mass.runner.params.perf.typecode == "A320"
            wait_until(lambda: not noise.is_disabled())
            page.get_by_text("(A320)", exact=False).first.wait_for()
            _plot_shots(page, _shots(tmp_path), "baw3ak-mass-typed")
    finally:
        app.stop()


LEARN_STAGES = (("wind: one bin (scalar Kalman filter)", "One bin: predict widens"),
                ("wind: two bins and C", "Two bins: C, and the gain"),
                ("wind: P and its off-diagonals", "P(k∣k) at second"),
                ("mass: resample", "The cloud before and after resampling"))


def test_learn_tab_lesson_plots(tmp_path: Path) -> None:
    """Each new lesson's plot drawn in the page, inside the panel, with its title."""
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    shots = _shots(tmp_path)
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=1366, height=768) as page:
            wait_until(lambda: app.sessions, timeout=180)
            (s,) = app.sessions.values()
            wait_until(lambda: s.mass.runner.done, timeout=180)
            if s.playback.playing:
                s.playback.toggle()
            page.get_by_role("tab", name="Learn", exact=True).click()
            for label, title in LEARN_STAGES:
                with s.lock:
                    if label.startswith("mass"):  # a weighed step, inside the climb
                        seg = s.mass.runner.target_segment()
                        assert seg is not None
                        s.playback.seek((seg[0] + seg[1]) / 2 - app.data.t_start)
                    s.learn.select(label)
                    if label.endswith("off-diagonals"):
                        s.learn.jump()
                plot = page.locator(".js-plotly-plot").filter(has_text=title).first
                plot.wait_for()  # drawn, with its title
                box = plot.bounding_box()
                assert box is not None and box["x"] >= 0 and box["x"] + box["width"] <= 1366, (
                    f"{label}: plot outside the page: {box}")
                if shots is not None:
                    name = label.split(": ")[1].split(" (")[0].replace(" ", "-")
                    plot.scroll_into_view_if_needed()
                    page.screenshot(path=str(shots / f"learn-{name}.png"), timeout=120_000)
                    plot.screenshot(path=str(shots / f"learn-{name}-plot.png"), timeout=60_000)
    finally:
        app.stop()
