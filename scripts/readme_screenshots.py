"""The pictures of docs/guide/app.md of the app, taken in Debian's Chromium at 1366×768 (a class
laptop).

    .venv/bin/python -m scripts.readme_screenshots   # docs/scene_legend.png, docs/learn.png

``scene_legend.png``: the terminal-area scene of ``sample_flights/sample.csv`` a few minutes in,
with the scene legend open. ``learn.png``: the Learn tab on the covariance heat map at the
second whose update is largest. The classroom picture (``docs/classroom.png``) comes from
``tests/viz_app/browser/test_classroom.py`` with ``VIZ_APP_SCREENSHOT_DIR`` set.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from tests.conftest import SAMPLES
from tests.viz_app.browser.chromium import chromium_page, wait_until
from tests.viz_app.conftest import args_for
from viz_app.server.serve import build_app

DOCS = Path(__file__).resolve().parents[1] / "docs"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DOCS)
    out = ap.parse_args().out
    app = build_app(args_for(SAMPLES / "sample.csv", particles=2000))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=1366, height=768) as page:
            wait_until(lambda: app.sessions, timeout=180)
            (s,) = app.sessions.values()
            wait_until(lambda: s.wind.estimate is not None, timeout=180)
            warning = page.get_by_text("Software WebGL rendering detected")
            if warning.count():  # headless Chromium draws without a GPU: not what users see
                warning.first.locator("xpath=../..").get_by_role("button").first.click()
            page.get_by_text("Scene legend", exact=True).first.click()
            time.sleep(4.0)  # the scene draws (software WebGL)
            page.screenshot(path=str(out / "scene_legend.png"))
            page.get_by_text("Scene legend", exact=True).first.click()  # folded again
            stage = next(n for n in s.learn.stages if "heat map" in n or "P and" in n)
            s.learn.select(stage)
            s.learn.jump()
            tab = page.get_by_role("tab", name="Learn", exact=True)
            tab.click()
            time.sleep(2.0)  # then the lesson at the top, not the panel's start
            tab.evaluate("e => e.scrollIntoView({block: 'start'})")
            time.sleep(2.0)
            page.screenshot(path=str(out / "learn.png"))
    finally:
        app.stop()
    print(f"wrote {out / 'scene_legend.png'} and {out / 'learn.png'}")


if __name__ == "__main__":
    main()
