"""Driving the app in Debian's Chromium with Playwright (shared by the browser test, the
benchmark and scripts/screenshot.py). Flags and locators: ../shared/notes (viser, browsers)."""

from __future__ import annotations

import os
import re
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

CHROMIUM = Path("/usr/bin/chromium")
READY = re.compile(r"^(Connected|viz-app)$")
# Software WebGL on a shared 2-core machine: at a load average of 15 the page took over 30 s to
# connect and to take a click (the app's and the previous version alike), at 1-3 a few seconds.
# The browser test checks what happens, not how fast: every wait on the page may take this long.
PAGE_TIMEOUT_MS = 180_000
FLAGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]

# Pixels of the largest WebGL canvas: how many distinct colours (a blank canvas has one).
CANVAS_COLOURS_JS = """() => {
  const cs = [...document.querySelectorAll('canvas')];
  if (!cs.length) return 0;
  const c = cs.reduce((a, b) => (a.width * a.height >= b.width * b.height ? a : b));
  const o = document.createElement('canvas'); o.width = c.width; o.height = c.height;
  const g = o.getContext('2d'); g.clearRect(0, 0, o.width, o.height); g.drawImage(c, 0, 0);
  const d = g.getImageData(0, 0, o.width, o.height).data; const seen = new Set();
  for (let i = 0; i < d.length; i += 4 * 97) seen.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
  return seen.size;
}"""


# The Chromium that ``shared_browser()`` launched: while it runs, ``context()`` opens a context in
# it instead of launching a browser per page (the browser tests share one: 2 s a launch).
_SHARED: Any = None


@contextmanager
def shared_browser() -> Iterator[Any]:
    """One Chromium for every page opened inside the block, each page in a browser context of its
    own: its own cookies, storage and cache, as a fresh profile gives."""
    global _SHARED
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=FLAGS, headless=True)
        _SHARED = browser
        try:
            yield browser
        finally:
            _SHARED = None
            browser.close()


@contextmanager
def context(width: int = 1600, height: int = 1000,
            init_script: str | None = None) -> Iterator[Any]:
    """A fresh browser context with one blank page (``ctx.pages[0]``): in the shared Chromium
    when ``shared_browser()`` runs, else in a Chromium launched for it on a fresh profile."""
    viewport = {"width": width, "height": height}
    with ExitStack() as stack:
        if _SHARED is not None:
            ctx = _SHARED.new_context(viewport=viewport)
            stack.callback(ctx.close)
        else:
            from playwright.sync_api import sync_playwright

            profile = stack.enter_context(tempfile.TemporaryDirectory())
            pw = stack.enter_context(sync_playwright())
            ctx = pw.chromium.launch_persistent_context(
                profile, executable_path=str(CHROMIUM), args=FLAGS, headless=True,
                viewport=viewport)
            stack.callback(ctx.close)
        ctx.set_default_timeout(PAGE_TIMEOUT_MS)
        if init_script:
            ctx.add_init_script(init_script)
        if not ctx.pages:
            ctx.new_page()
        yield ctx


@contextmanager
def chromium_page(url: str, width: int = 1600, height: int = 1000,
                  init_script: str | None = None, connect_s: float | None = None) -> Iterator[Any]:
    with context(width, height, init_script) as ctx:
        page = ctx.pages[0]
        page.goto(url)
        # viser's panel says "Connected" until the server's theme gives its label
        # ("viz-app"): a loaded machine can miss the first, so either will do
        page.get_by_text(READY).first.wait_for(
            timeout=PAGE_TIMEOUT_MS if connect_s is None else connect_s * 1000)
        yield page


def wait_until(pred: Callable[[], object], timeout: float = 60.0, every: float = 0.02) -> float:
    """Seconds until ``pred()`` is true; AssertionError after ``timeout``."""
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < timeout:
        if pred():
            return time.perf_counter() - t0
        time.sleep(every)
    raise AssertionError(f"not within {timeout} s")


def element(page: Any, handle: Any) -> Any:
    """The DOM element of a viser GUI handle (its id is the handle's uuid)."""
    return page.locator(f'[id="{handle._impl.uuid}"]')


def inner_html(page: Any, handle: Any) -> str:
    return element(page, handle).first.inner_html()


def require_browser() -> bool:
    """True: the browser must be there (CI sets VIZ_APP_REQUIRE_BROWSER)."""
    return bool(os.environ.get("VIZ_APP_REQUIRE_BROWSER"))
