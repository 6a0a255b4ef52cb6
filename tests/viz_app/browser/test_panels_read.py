"""Every panel reads at 1366×768, on three bundled files (a terminal area, a climb without a
typecode, a recorded A320 climb): each tab's first plot above the fold, no title or tick label
cut by its plot, every plot keyed, no "--" hover legend. The screenshots of each tab go where
VIZ_APP_SCREENSHOT_DIR says (CI keeps them as artefacts)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from tests.conftest import SAMPLES
from tests.viz_app.browser.chromium import chromium_page, wait_until
from tests.viz_app.browser.panel_probe import INIT_JS, plots, tabs_top
from tests.viz_app.conftest import args_for
from viz_app.server.serve import build_app

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("browser_ok")]

WIDTH, HEIGHT = 1366, 768
SEEN_PX = 120  # of the first plot that must lie above the fold
TABS_MAX_PX = 450  # where the tabs may start at most (they started at 700 with every box open)
FILES = [("sample.csv", {}), ("climb_BAW3AK_LFBO.csv", {"aircraft": "A320"}),
         ("climb_fuelflow_a320.csv", {})]


def _shot(page, name: str) -> None:
    d = os.environ.get("VIZ_APP_SCREENSHOT_DIR")
    if d:
        Path(d).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(d) / f"panels-{name}.png"), timeout=120_000)


@pytest.mark.parametrize(("name", "kw"), FILES, ids=[f for f, _ in FILES])
def test_every_tab_reads_at_1366x768(name: str, kw: dict) -> None:
    app = build_app(args_for(SAMPLES / name, particles=2000, **kw))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=WIDTH, height=HEIGHT,
                           init_script=INIT_JS) as page:
            wait_until(lambda: app.sessions, timeout=180)
            (s,) = app.sessions.values()
            wait_until(lambda: s.wind.estimate is not None and s.mass.runner.done,
                       timeout=180)
            # the panel settles as the last GUI messages arrive: its layout once settled
            try:
                wait_until(lambda: (t := tabs_top(page)) is not None and t <= TABS_MAX_PX,
                           timeout=20)
            finally:
                _shot(page, f"{Path(name).stem}-start")
            problems = []
            for label in ("Wind", "Mass", "Compare", "Learn"):
                page.get_by_role("tab", name=label, exact=True).click()
                time.sleep(1.5)  # the tab's plots draw
                shown = plots(page)
                _shot(page, f"{Path(name).stem}-{label}")
                if label != "Compare":  # nothing to compare before A is pinned: no plot
                    assert shown, f"{label}: no plot shown"
                    first = min(p["top"] for p in shown)
                    assert first <= HEIGHT - SEEN_PX, f"{label}: first plot at {first} px"
                problems += [f"{label} / {p['title'][:40]!r}: {x}" for p in shown
                             for x in p["probs"]]
            assert not problems, "; ".join(problems)
    finally:
        app.stop()
