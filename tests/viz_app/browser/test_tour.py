"""The guided tour in Chromium: each Next does what its step says, on the server and in the page
(speed and Play, the paused second of the largest update, the Learn stage, α), and Back
returns. A screenshot of each step goes where VIZ_APP_SCREENSHOT_DIR says (none without it).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SAMPLES
from tests.viz_app.browser.chromium import chromium_page, element, wait_until
from tests.viz_app.conftest import args_for
from viz_app.server.serve import build_app
from viz_app.session.tour import STEPS

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("browser_ok")]

SHOTS_ENV = "VIZ_APP_SCREENSHOT_DIR"


def _shot(page, name: str) -> None:
    d = os.environ.get(SHOTS_ENV)
    if d:
        Path(d).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(d) / f"tour-{name}.png"), timeout=120_000)


def _step_shown(page, n: int) -> bool:
    """The tour's text in the page reads "n/N · TITLE"."""
    text = f"{n}/{len(STEPS)} · {STEPS[n - 1].title}."
    return page.get_by_text(text, exact=False).count() > 0


def _value(page, handle) -> float:
    """A slider's value as the page shows it."""
    return float(element(page, handle).get_by_role("slider").get_attribute("aria-valuenow"))


def test_tour_first_steps_in_chromium() -> None:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=1366, height=768) as page:
            wait_until(lambda: app.sessions, timeout=180)
            (s,) = app.sessions.values()
            tour = s.tour
            page.get_by_text("Guided tour: start here", exact=True).click()  # closed at first
            wait_until(lambda: _step_shown(page, 1), timeout=180)
            nxt = page.get_by_role("button", name="Next ▶", exact=True)
            back = page.get_by_role("button", name="◀ Back", exact=True)
            assert back.is_disabled() and not s.playback.playing
            _shot(page, "1")

            # 2: "Playing at 60×"
            time.sleep(0.1)
            nxt.click()
            wait_until(lambda: tour.step == 1 and s.playback.playing, timeout=60)
            assert s.playback.speed == 60.0
            wait_until(lambda: _step_shown(page, 2))
            speed = page.get_by_role("combobox", name="Speed", exact=True)
            wait_until(lambda: "60×" in (speed.input_value() or speed.inner_text()))
            page.get_by_role("button", name="Pause", exact=True).wait_for()
            t0 = s.playback.time_s
            wait_until(lambda: s.playback.time_s >= t0 + 60, timeout=60)  # a minute a second
            # the camera moved to the profile column: the browser reports where it now is
            wait_until(lambda: np.allclose(s.client.camera.position, (-4.0, -14.0, 9.0),
                                           atol=0.5), timeout=60)
            _shot(page, "2")

            # 3: "Paused at the second whose update moved the estimate most", Learn: building C
            time.sleep(0.1)
            nxt.click()
            wait_until(lambda: tour.step == 2 and not s.playback.playing, timeout=60)
            want = s.largest_update_second()
            assert want is not None and s.playback.time_s == int(want)
            slider = s.playback.controls.time_slider
            wait_until(lambda: _value(page, slider) == int(want))  # the page's time slider
            page.get_by_role("button", name="Play", exact=True).wait_for()
            assert s.learn.controls.stage.value == "wind: building C"
            learn = page.get_by_role("tab", name="Learn", exact=True)  # opened by the tour
            wait_until(lambda: learn.get_attribute("aria-selected") == "true", timeout=30)
            stage = page.get_by_role("combobox", name="Stage", exact=True)
            wait_until(lambda: "building C" in (stage.input_value() or stage.inner_text()))
            assert _step_shown(page, 3)
            _shot(page, "3")

            # 4: "α is now 3 per NM", last step: Next disabled, the Wind tab open again
            time.sleep(0.1)
            nxt.click()
            wind = page.get_by_role("tab", name="Wind", exact=True)
            wait_until(lambda: wind.get_attribute("aria-selected") == "true", timeout=30)
            wait_until(lambda: tour.step == 3 and s.wind.settings.alpha == 3.0, timeout=120)
            wait_until(lambda: _value(page, s.wind.controls.alpha) == 3.0)
            assert s.learn.controls.stage.value == "wind: S and K"
            wait_until(lambda: nxt.is_disabled())
            _shot(page, "4")

            # Back: the third step's text again
            time.sleep(0.1)
            back.click()
            wait_until(lambda: tour.step == 2 and _step_shown(page, 3))
    finally:
        app.stop()
