"""Instructor tools in Chromium: a deep link opens the app on its time, tab, lesson and
settings; in classroom mode a follower tab moves with the lead tab (time, tab, lesson, α) and
the lead sees the follower's answer counted. Screenshots go where VIZ_APP_SCREENSHOT_DIR says
(none without it)."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import SAMPLES
from tests.viz_app.browser.chromium import (
    PAGE_TIMEOUT_MS,
    READY,
    context,
    element,
    wait_until,
)
from tests.viz_app.conftest import args_for
from viz_app.server.serve import App, build_app
from viz_app.session.session import Session

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("browser_ok")]

SHOTS_ENV = "VIZ_APP_SCREENSHOT_DIR"
WAIT_S = PAGE_TIMEOUT_MS / 1000


def _shot(page: Any, name: str) -> None:
    if os.environ.get(SHOTS_ENV):
        d = Path(os.environ[SHOTS_ENV])
        d.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(d / f"{name}.png"), timeout=120_000)


@contextmanager
def browser() -> Iterator[Any]:
    """``open(url)`` gives a page in a context of its own (own cookies), in the tests' shared
    Chromium; every context closes at the end of the block."""
    with ExitStack() as stack:
        def open_page(url: str) -> Any:
            page = stack.enter_context(context(1366, 900)).pages[0]
            page.goto(url)
            page.get_by_text(READY).first.wait_for()
            return page
        yield open_page


def _new_session(app: App, before: set[int]) -> Session:
    wait_until(lambda: set(app.sessions) - before, timeout=WAIT_S)
    (cid,) = set(app.sessions) - before
    return app.sessions[cid]


def _selected_tab(page: Any) -> str:
    return page.locator('[role=tab][aria-selected="true"]').first.inner_text().strip()


def _link_in_page(page: Any) -> str:
    """The text of the page's input that holds a deep link ("" when none does)."""
    return str(page.evaluate("() => [...document.querySelectorAll('input, textarea')]"
                             ".map(i => i.value)"
                             ".find(v => v.startsWith('http') && v.includes('/view/')) || ''"))


def test_deep_link_restores_its_view() -> None:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    link = "/view/t=600&tab=learn&lesson=wind-s-and-k&alpha=2.5&bin=1000&seed=7&question=2"
    try:
        with browser() as open_page:
            page = open_page(f"http://127.0.0.1:{app.port}{link}")
            s = _new_session(app, set())
            # the server's view: what the link says
            assert s.playback.time_s == 600
            assert (s.wind.settings.alpha, s.wind.settings.bin_ft) == (2.5, 1000.0)
            assert s.mass.settings.seed == 7
            assert s.learn.controls.stage.value == "wind: S and K"
            # the page's view: the Learn tab open (clicked by the page, reported back)
            wait_until(lambda: _selected_tab(page) == "Learn", timeout=WAIT_S)
            wait_until(lambda: s.tools.tab.current == "Learn", timeout=WAIT_S)
            stage = page.get_by_role("combobox", name="Stage", exact=True)
            assert stage.input_value() == "wind: S and K"
            page.get_by_text("S and K", exact=False).first.wait_for()
            _shot(page, "deep-link-learn")
            page.get_by_role("tab", name="Wind", exact=True).click()
            thumb = element(page, s.wind.controls.alpha).get_by_role("slider")
            wait_until(lambda: thumb.get_attribute("aria-valuenow") == "2.5", timeout=WAIT_S)
            wait_until(lambda: s.tools.tab.current == "Wind", timeout=WAIT_S)
            # the link of this view, in the page, says the same (on the Mass tab now)
            page.get_by_role("tab", name="Mass", exact=True).click()
            wait_until(lambda: s.tools.tab.current == "Mass", timeout=WAIT_S)
            # the links folder is open: the tab opened on a link
            page.get_by_role("button", name="Link to this view", exact=True).click()
            wait_until(lambda: "tab=mass" in _link_in_page(page), timeout=WAIT_S)
            for part in ("t=600", "alpha=2.5", "bin=1000", "seed=7", "lesson=wind-s-and-k"):
                assert part in _link_in_page(page)
            _shot(page, "deep-link-mass")
    finally:
        app.stop()


def test_follower_moves_with_the_lead_tab() -> None:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000, classroom=True))
    assert app.classroom is not None and app.lead_path is not None
    base = f"http://127.0.0.1:{app.port}"
    try:
        with browser() as open_page:
            lead_page = open_page(base + app.lead_path)
            assert lead_page.url.rstrip("/") == base  # the token is not left in the address
            lead = _new_session(app, set())
            assert lead.tools.lead
            follower_page = open_page(base + "/")
            f = _new_session(app, {lead.client.client_id})
            assert not f.tools.lead and f.tools.following()
            # the lead opens the Learn tab, a stage and question 1, and moves α and the time
            lead_page.get_by_role("tab", name="Learn", exact=True).click()
            wait_until(lambda: _selected_tab(follower_page) == "Learn", timeout=WAIT_S)
            lead_page.get_by_role("combobox", name="Stage", exact=True).click()
            lead_page.get_by_role("option", name="wind: R from d", exact=True).click()
            wait_until(lambda: f.learn.controls.stage.value == "wind: R from d", timeout=WAIT_S)
            stage = follower_page.get_by_role("combobox", name="Stage", exact=True)
            wait_until(lambda: stage.input_value() == "wind: R from d", timeout=WAIT_S)
            lead_page.get_by_role("tab", name="Wind", exact=True).click()
            wait_until(lambda: _selected_tab(follower_page) == "Wind", timeout=WAIT_S)
            time.sleep(0.1)
            thumb = element(lead_page, lead.wind.controls.alpha).get_by_role("slider")
            thumb.focus()
            thumb.press("End")
            wait_until(lambda: f.wind.settings.alpha == lead.wind.settings.alpha > 0.5,
                       timeout=WAIT_S)
            f_thumb = element(follower_page, f.wind.controls.alpha).get_by_role("slider")
            wait_until(lambda: f_thumb.get_attribute("aria-valuenow")
                       == thumb.get_attribute("aria-valuenow"), timeout=WAIT_S)
            time.sleep(0.1)
            t_thumb = element(lead_page, lead.playback.controls.time_slider).get_by_role("slider")
            t_thumb.focus()
            t_thumb.press("Home")
            wait_until(lambda: f.playback.time_s == lead.playback.time_s == 0, timeout=WAIT_S)
            _shot(lead_page, "classroom-lead")
            _shot(follower_page, "classroom-follower")
            # the follower answers question 1; the lead's panel counts it
            follower_page.get_by_role("tab", name="Learn", exact=True).click()
            time.sleep(0.1)
            follower_page.get_by_role("combobox", name="Your answer", exact=True).click()
            follower_page.get_by_role("option", name="B. ", exact=False).first.click()
            lead_page.get_by_text("(1 answered)", exact=False).first.wait_for()
            lead_page.get_by_role("tab", name="Learn", exact=True).click()
            _shot(lead_page, "classroom-lead-counts")
            # unticked: the follower keeps its own view
            follower_page.get_by_text("Classroom and links", exact=True).click()  # closed
            follower_page.get_by_text("Follow the instructor", exact=True).click()
            wait_until(lambda: not f.tools.following(), timeout=WAIT_S)
            time.sleep(0.1)
            t_thumb.focus()
            t_thumb.press("End")
            wait_until(lambda: lead.playback.time_s == app.data.duration_s, timeout=WAIT_S)
            time.sleep(3 * app.classroom.tick_s)
            assert f.playback.time_s == 0
    finally:
        app.stop()
