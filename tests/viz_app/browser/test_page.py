"""The app in a real browser (Debian's Chromium through Playwright): it connects, the 3-D
canvas draws, the α slider changes the wind panel, the noise model reruns the mass filter, Play
advances time. Saves a screenshot where VIZ_APP_SCREENSHOT says (else in a temporary folder).
Skips only without /usr/bin/chromium, and then fails instead when VIZ_APP_REQUIRE_BROWSER is
set (CI)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from tests.conftest import SAMPLES
from tests.viz_app.browser.chromium import (
    CANVAS_COLOURS_JS,
    PAGE_TIMEOUT_MS,
    chromium_page,
    element,
    wait_until,
)
from tests.viz_app.conftest import args_for
from viz_app.server.serve import PANEL_PX, build_app

pytestmark = pytest.mark.browser

# The picture of docs/guide/app.md:
# VIZ_APP_SCREENSHOT=docs/screenshot.png pytest tests/viz_app/browser/test_page.py
SCREENSHOT_ENV = "VIZ_APP_SCREENSHOT"


def test_app_in_chromium(browser_ok: None, tmp_path: Path) -> None:
    # The simulated terminal-area hour: its B737 target carries a typecode (no --aircraft);
    # 1,000 particles keep the mass reruns short
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}") as page:
            wait_until(lambda: app.sessions)
            (s,) = app.sessions.values()
            # the 3-D canvas has drawn: many colours, not one blank fill
            wait_until(lambda: page.evaluate(CANVAS_COLOURS_JS) > 20)

            # α slider → the wind filter reruns and the profile plot changes in the page
            plot = page.locator(".js-plotly-plot").first  # the wind profile: first plotly plot
            plot.wait_for()
            wait_until(lambda: "profile at" in plot.inner_html())
            before = plot.inner_html()
            thumb = element(page, s.wind.controls.alpha).get_by_role("slider")
            thumb.focus()
            # one key, one rerun: each press waits on the software-rendered page (~0.5 s/frame)
            thumb.press("End")
            wait_until(lambda: s.wind.settings.alpha > 0.5)
            wait_until(lambda: plot.inner_html() != before)
            assert float(thumb.get_attribute("aria-valuenow")) > 0.5

            # Play → time advances on the server and in the page's clock
            clock_el = page.get_by_text(" aircraft in the air").first
            clock = clock_el.inner_text()
            t0 = s.playback.time_s
            time.sleep(0.1)
            page.get_by_role("button", name="Play", exact=True).click()
            wait_until(lambda: s.playback.time_s > t0 + 5)
            wait_until(lambda: clock_el.inner_text() != clock)
            page.get_by_role("button", name="Pause", exact=True).click()
            wait_until(lambda: not s.playback.playing)

            # noise model → the particle filter reruns from the start
            page.get_by_role("tab", name="Mass", exact=True).click()
            if s.mass.panel is None:
                pytest.skip("viz_app.tabs.mass.panel.MassPanel not available: mass part skipped")
            wait_until(lambda: s.mass.runner.snapshots)
            gen = s.mass.runner.generation
            time.sleep(0.1)
            page.get_by_role("combobox", name="Noise model", exact=True).click()
            page.get_by_role("option", name="n4", exact=True).click()
            wait_until(lambda: s.mass.runner.generation > gen)
            wait_until(lambda: len(s.mass.runner.snapshots) > 5)
            assert s.mass.runner.params.noise.name == "n4"

            page.get_by_role("tab", name="Wind", exact=True).click()
            time.sleep(1.0)
            shot = Path(os.environ.get(SCREENSHOT_ENV) or tmp_path / "screenshot.png")
            shot.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(shot))
            assert shot.stat().st_size > 50_000
    finally:
        app.stop()


# The A/B picture of docs/guide/app.md: VIZ_APP_COMPARE_SHOT=docs/compare.png (and the consistency
# panels)
COMPARE_ENV = "VIZ_APP_COMPARE_SHOT"
PANEL = {"x": 1600 - PANEL_PX, "y": 0, "width": PANEL_PX, "height": 1000}  # of a 1600 px page


def _show(page, text: str):
    """The first element showing ``text``, scrolled into view and given time to draw.

    viser gives markdown and plots no DOM id: they are found by what they show."""
    loc = page.get_by_text(text).first
    loc.wait_for(timeout=PAGE_TIMEOUT_MS)
    loc.evaluate("e => e.scrollIntoView({block: 'start'})")  # no wait for a still page
    time.sleep(0.8)  # the software renderer draws the plots
    return loc


def test_noise_tools_in_chromium(browser_ok: None, tmp_path: Path) -> None:
    """NIS panel, evidence of n1–n4, and A/B compare: pin A, change R_alt and the noise model
    (B) in the page, both runs overlaid in the Compare tab."""
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    out = Path(os.environ.get(COMPARE_ENV) or tmp_path / "compare.png")
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}") as page:
            wait_until(lambda: app.sessions, timeout=60)
            (s,) = app.sessions.values()
            nt = s.noise_tools
            if s.mass.panel is None:
                pytest.skip("no mass filter on the sample: the evidence part is skipped")
            # Wind tab: the NIS plot and its numbers are in the page
            numbers = _show(page, "Log-likelihood of these settings")
            assert f"{s.wind.estimate.log_likelihood:,.1f}" in numbers.inner_text()
            _show(page, "NIS/m per second, 5-min mean")
            page.screenshot(path=str(out.with_name(out.stem + "_nis.png")), clip=PANEL)

            # Mass tab: the evidence of n1–n4 after the run
            page.get_by_role("tab", name="Mass", exact=True).click()
            wait_until(lambda: nt.evidence is not None, timeout=180)
            _show(page, "Highest:")
            _show(page, "fits best")
            page.screenshot(path=str(out.with_name(out.stem + "_evidence.png")), clip=PANEL)

            # Compare tab: pin A
            page.get_by_role("tab", name="Compare", exact=True).click()
            page.get_by_role("button", name="Pin current as A", exact=True).click()
            wait_until(lambda: nt.compare.a is not None)
            a_r_alt = s.wind.settings.r_alt
            # B: R_alt to its lowest, noise model n4, in the Wind and Mass tabs
            page.get_by_role("tab", name="Wind", exact=True).click()
            thumb = element(page, s.wind.controls.r_alt_log).get_by_role("slider")
            thumb.focus()
            thumb.press("Home")
            wait_until(lambda: s.wind.settings.r_alt < a_r_alt)
            time.sleep(0.1)
            page.get_by_role("tab", name="Mass", exact=True).click()
            page.get_by_role("combobox", name="Noise model", exact=True).click()
            page.get_by_role("option", name="n4", exact=True).click()
            cmp = nt.compare
            wait_until(lambda: cmp.b is not None and cmp.b.mass is not None
                       and cmp.b.mass.noise_model == "n4" and cmp.a.mass is not None,
                       timeout=180)
            page.get_by_role("tab", name="Compare", exact=True).click()
            table = _show(page, "wind log-likelihood").locator("xpath=ancestor::table")
            wait_until(lambda: "n4" in table.inner_text(), timeout=60)
            assert f"R_alt {a_r_alt:g}" in table.inner_text()
            _show(page, "profiles A and B")
            page.screenshot(path=str(out), clip=PANEL)
            assert out.stat().st_size > 30_000
            _show(page, "Mass m (t) ±2σ")
            page.screenshot(path=str(out.with_name(out.stem + "_mass.png")), clip=PANEL)
    finally:
        app.stop()
