"""The Export tab in Chromium: the Screenshot downloads the browser's scene with the panel plots
under it, its notice shows under the button; a recording of the whole file downloads and plays
back in viser's own player, served as docs/guide/app.md says (``viser-build-client``, a static HTTP
server, ``?playbackPath=``). Pictures go where VIZ_APP_SCREENSHOT_DIR says (none without it).
"""

from __future__ import annotations

import functools
import http.server
import io
import os
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from tests.conftest import SAMPLES
from tests.viz_app.browser.chromium import (
    CANVAS_COLOURS_JS,
    chromium_page,
    context,
    wait_until,
)
from tests.viz_app.conftest import args_for, screenshot_cells
from viz_app.server.serve import build_app

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("browser_ok")]


def _shot(page, name: str) -> None:
    d = os.environ.get("VIZ_APP_SCREENSHOT_DIR")
    if d:
        Path(d).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(d) / f"export-{name}.png"), timeout=120_000)


@contextmanager
def _plain_page(url: str) -> Iterator[Any]:
    """A page of ``url`` (no viser server behind it: no "Connected" to wait for)."""
    with context(1366, 768) as ctx:
        page = ctx.pages[0]
        page.goto(url)
        yield page


def _below(page, button: str, text: str) -> None:
    """The notice ``text`` shows right under the button labelled ``button``."""
    note = page.get_by_text(text, exact=False).first
    note.wait_for()
    b = page.get_by_role("button", name=button, exact=True).bounding_box()
    n = note.bounding_box()
    assert b is not None and n is not None
    assert 0 <= n["y"] - (b["y"] + b["height"]) < 60, (b, n)


def test_screenshot_and_whole_file_recording_in_chromium(tmp_path: Path) -> None:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=1366, height=768) as page:
            wait_until(lambda: app.sessions, timeout=180)
            (s,) = app.sessions.values()
            wait_until(lambda: page.evaluate(CANVAS_COLOURS_JS) > 20, timeout=180)
            wait_until(lambda: s.mass.runner.done, timeout=180)
            page.get_by_role("tab", name="Export", exact=True).click()
            with page.expect_download(timeout=180_000) as dl:
                page.get_by_role("button", name="Screenshot (PNG)", exact=True).click()
            name = dl.value.suggested_filename
            assert name.startswith("sample_") and name.endswith(".png")
            png = Path(dl.value.path()).read_bytes()
            scene, cells = screenshot_cells(png, len(s.plots()))
            # the browser's own canvas on top: many colours, not a blank fill
            assert len(np.unique(scene.reshape(-1, 3)[::11], axis=0)) > 50
            for cell in cells:
                assert np.any(cell < 235, axis=-1).mean() > 0.03
            _below(page, "Screenshot (PNG)", f"Saved {name}")
            _shot(page, "screenshot-notice")
            d = os.environ.get("VIZ_APP_SCREENSHOT_DIR")
            if d:
                Image.open(io.BytesIO(png)).save(Path(d) / "export-screenshot.png")

            time.sleep(0.1)
            page.get_by_role("combobox", name="Recording span", exact=True).click()
            page.get_by_role("option", name="the whole file", exact=True).click()
            wait_until(lambda: s.exports.span.value == "the whole file")
            time.sleep(0.1)
            with page.expect_download(timeout=300_000) as dl:
                page.get_by_role("button", name="Scene recording (.viser)", exact=True).click()
            rec = dl.value.suggested_filename
            assert rec.endswith("_whole.viser")
            _below(page, "Scene recording (.viser)", f"Saved {rec}")
            site = tmp_path / "site"
            site.mkdir()
            shutil.copy(dl.value.path(), site / "recording.viser")
    finally:
        app.stop()

    # played back as docs/guide/app.md says
    build = Path(sys.executable).with_name("viser-build-client")
    subprocess.run([str(build), "--out-dir", str(site / "viser-client")], check=True,
                   capture_output=True, timeout=120)
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(site))
    handler.log_message = lambda *a, **k: None  # type: ignore[method-assign]
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    try:
        url = (f"http://127.0.0.1:{srv.server_port}/viser-client/"
               "?playbackPath=/recording.viser")
        with _plain_page(url) as page:
            wait_until(lambda: page.evaluate(CANVAS_COLOURS_JS) > 20, timeout=180)
            clock = page.locator("input").first  # the player's time box
            first = clock.input_value()
            wait_until(lambda: clock.input_value() != first, timeout=60)  # it plays
            _shot(page, "playback")
    finally:
        srv.shutdown()
