"""The app as a user sees it, in Debian's Chromium (software WebGL) through Playwright.

- Slider-to-redraw latency for α and Q (its log₁₀ slider): a key press on the slider's thumb
  until the wind panel's profile plot changes in the page. Both ends are timed inside the page
  (``performance.now()``: a capture-phase ``keydown`` listener and a ``MutationObserver`` on the
  plot's element), so the polling of Playwright does not add its round trips. Median of
  ``PRESSES`` presses, ``GAP_S`` between them (the client's 50 ms GUI throttle, see the notes).
- Playback at 10k and 100k particles, Mass tab showing, from the target's climb, at the
  default 10× speed: for about ``PLAY_S`` seconds, the server's time steps (redraws) per
  second and simulated seconds per wall second, the clock updates the page displayed per
  second, and the simulated seconds the page's time slider advanced per wall second (10
  means keeping up with 10×). The wall time runs from Play to the last reading (Playwright's
  calls wait on the busy page, so it exceeds ``PLAY_S``).
- Mass control to redraw at 10k and 100k particles (the tab's default), paused in the target's
  climb: a click on another noise model until the mass/thrust cloud plot changes in the page
  (the restarted filter's first snapshot drawn), timed in the page; median of the five models
  in ``MODELS``, each run left to finish before the next.
- Time to the first drawn scene at 1366×768, for the first tab of a fresh server and for a
  tenth opened while nine are connected (headless websocket clients: in a class each browser
  draws on its own machine): from the page's ``goto`` until the 3-D canvas shows the scene
  (more than 20 colours) and until the Wind tab's profile plot is drawn.
- The machine's load average is printed: on a shared 2-core machine the figures move with it.

    python -m benchmarks.bench_browser
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from typing import Any

from benchmarks.report import record
from tests.viz_app.browser.chromium import (
    CANVAS_COLOURS_JS,
    CHROMIUM,
    FLAGS,
    chromium_page,
    element,
    wait_until,
)
from viz_app.server.serve import build_app
from viz_app.session.session import Session

SAMPLE = "sample_flights/sample.csv"
PRESSES = 5
GAP_S = 0.3
PLAY_S = 5.0
TABS = 10

WATCH_JS = """([plot, clock]) => {
  window.__kd = null; window.__mut = null; window.__clock = 0;
  document.addEventListener('keydown', () => {
    window.__kd = performance.now(); window.__mut = null;
  }, true);
  new MutationObserver(() => {
    if (window.__kd !== null && window.__mut === null) window.__mut = performance.now();
  }).observe(plot.parentElement,
             {subtree: true, childList: true, attributes: true, characterData: true});
  new MutationObserver(() => { window.__clock += 1; })
    .observe(clock.parentElement, {subtree: true, childList: true, characterData: true});
}"""


def args(particles: int) -> argparse.Namespace:
    return argparse.Namespace(flight=SAMPLE, host="127.0.0.1", port=8765, aircraft=None,
                              target=None, own=None, ground=None, particles=particles)


def open_app(particles: int) -> Any:
    return build_app(args(particles))


def ready(app: Any, page: Any) -> Session:
    wait_until(lambda: app.sessions, timeout=30)
    (s,) = app.sessions.values()
    wait_until(lambda: page.evaluate(CANVAS_COLOURS_JS) > 20, timeout=30)
    plot = page.locator(".js-plotly-plot").first  # the wind profile: first plotly plot
    plot.wait_for(timeout=30_000)
    wait_until(lambda: "profile at" in plot.inner_html(), timeout=30)
    clock = page.get_by_text(" aircraft in the air").first
    page.evaluate(WATCH_JS, [plot.element_handle(), clock.element_handle()])
    return s


def slider_latency(page: Any, s: Session, handle: Any, attr: str) -> list[float]:
    """Seconds from each key press to the profile plot's first change, measured in the page."""
    thumb = element(page, handle).get_by_role("slider")
    thumb.focus()
    out = []
    for _ in range(PRESSES):
        before = getattr(s.wind.settings, attr)
        thumb.press("ArrowRight")
        wait_until(lambda b=before: getattr(s.wind.settings, attr) != b, timeout=30)
        wait_until(lambda: page.evaluate("window.__mut !== null"), timeout=30)
        out.append(page.evaluate("(window.__mut - window.__kd) / 1000"))
        time.sleep(GAP_S)
    return out


def playback(page: Any, s: Session) -> dict[str, float]:
    page.get_by_role("tab", name="Mass", exact=True).click()
    # the filter has run through
    wait_until(lambda: s.mass.controls.progress.value >= 100.0, timeout=300)
    page.get_by_role("button", name="Go to the target's climb", exact=True).click()
    wait_until(lambda: s.playback.time_s > 0, timeout=30)
    time.sleep(1.0)
    slider = element(page, s.playback.controls.time_slider).get_by_role("slider")
    v0, r0, c0 = float(slider.get_attribute("aria-valuenow")), s.redraws, page.evaluate(
        "window.__clock")
    s0 = s.playback.time_s
    t0 = time.perf_counter()
    page.get_by_role("button", name="Play", exact=True).click()
    time.sleep(PLAY_S)
    s1 = s.playback.time_s
    v1, r1, c1 = float(slider.get_attribute("aria-valuenow")), s.redraws, page.evaluate(
        "window.__clock")
    dt = time.perf_counter() - t0
    page.get_by_role("button", name="Pause", exact=True).click()
    wait_until(lambda: not s.playback.playing, timeout=60)
    return {"server_steps_per_s": (r1 - r0) / dt, "server_sim_s_per_s": (s1 - s0) / dt,
            "page_clock_updates_per_s": (c1 - c0) / dt,
            "page_sim_s_per_s": (v1 - v0) / dt, "wall_s": dt}


CLOUD_JS = """() => {
  window.__pick = null; window.__cloud = null;
  for (const kind of ['pointerdown', 'mousedown', 'click']) {
    document.addEventListener(kind, (e) => {
      if (window.__pick === null && e.target.closest('[role=option]')) {
        window.__pick = performance.now(); window.__cloud = null; }
    }, true);
  }
  new MutationObserver((records) => {  // viser may replace the plot's nodes: watch the page
    if (window.__pick === null || window.__cloud !== null) return;
    for (const r of records) {
      const el = r.target.nodeType === 1 ? r.target : r.target.parentElement;
      const plot = el && el.closest('.js-plotly-plot');
      if (plot && plot.textContent.includes('Particles (m')) {
        window.__cloud = performance.now(); return; }
    }
  }).observe(document.body, {subtree: true, childList: true, attributes: true,
                             characterData: true});
}"""
MODELS = ("n3", "n1", "n4", "n2", "n3")


def mass_control_latency(page: Any, s: Session) -> list[float]:
    """Seconds from picking another noise model (the option's click, in the page) to the
    mass/thrust cloud's first change: the restarted filter's first snapshot drawn."""
    page.evaluate(CLOUD_JS)
    out = []
    for model in MODELS:
        page.evaluate("window.__pick = null; window.__cloud = null;")
        gen = s.mass.runner.generation
        page.get_by_role("combobox", name="Noise model", exact=True).click()
        page.get_by_role("option", name=model, exact=True).click()
        wait_until(lambda g=gen: s.mass.runner.generation > g, timeout=30)
        wait_until(lambda: page.evaluate("window.__pick !== null && window.__cloud !== null"),
                   timeout=60)
        out.append(page.evaluate("(window.__cloud - window.__pick) / 1000"))
        wait_until(lambda: s.mass.runner.done, timeout=300)
        time.sleep(GAP_S)
    return out


def _first_draw(url: str) -> tuple[float, float]:
    """(seconds to the drawn scene, seconds to the drawn profile plot) of a page opening
    ``url`` in a fresh Chromium at 1366×768."""
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as profile, sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            profile, executable_path=str(CHROMIUM), args=FLAGS, headless=True,
            viewport={"width": 1366, "height": 768})
        try:
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            t0 = time.perf_counter()
            page.goto(url)
            wait_until(lambda: page.evaluate(CANVAS_COLOURS_JS) > 20, timeout=300)
            scene = time.perf_counter() - t0
            plot = page.locator(".js-plotly-plot").first
            wait_until(lambda: "profile at" in plot.inner_html(), timeout=300)
            return scene, time.perf_counter() - t0
        finally:
            ctx.close()


def first_draws(others: int = TABS - 1) -> tuple[tuple[float, float], tuple[float, float]]:
    """Time to the first draw of the first tab of a fresh server, and of a tab opened while
    ``others`` more are connected (headless websocket clients: in a class each browser draws
    on its own machine, the server serves them all)."""
    from tests.viz_app.fake_client import FakeClient

    app = open_app(10_000)
    try:
        first = _first_draw(f"http://127.0.0.1:{app.port}")
        clients = [FakeClient(app.port) for _ in range(others)]
        wait_until(lambda: len(app.sessions) >= others, timeout=300)
        try:
            later = _first_draw(f"http://127.0.0.1:{app.port}")
        finally:
            for c in clients:
                c.close()
    finally:
        app.stop()
    return first, later


def main() -> None:
    if not CHROMIUM.exists():
        raise SystemExit(f"{CHROMIUM} missing (apt-get install chromium)")
    rows: list[tuple[str, str]] = []
    figures: list[tuple[str, float, str]] = []
    for k, (scene, plot) in zip((1, TABS), first_draws(), strict=True):
        figures.append((f"tab {k}: page load → scene drawn", scene, "s"))
        figures.append((f"tab {k}: page load → profile plot drawn", plot, "s"))
        rows.append((f"tab {k} (1366×768): page load → scene drawn / profile plot drawn",
                     f"{scene:.1f} s / {plot:.1f} s"))
    for particles in (10_000, 100_000):
        app = open_app(particles)
        try:
            with chromium_page(f"http://127.0.0.1:{app.port}") as page:
                s = ready(app, page)
                if particles == 10_000:
                    wc = s.wind.controls
                    for name, handle, attr in (("α", wc.alpha, "alpha"), ("Q", wc.q_log, "q")):
                        lat = slider_latency(page, s, handle, attr)
                        figures.append((f"{name} slider → profile redraw (median)",
                                        1000 * statistics.median(lat), "ms"))
                        rows.append((f"{name} slider → profile redraw, median of {len(lat)}",
                                     f"{1000 * statistics.median(lat):.0f} ms (min "
                                     f"{1000 * min(lat):.0f}, max {1000 * max(lat):.0f})"))
                p = playback(page, s)
                figures.append((f"playback 10×, {particles:,} particles: page sim s per s",
                                p["page_sim_s_per_s"], "s/s"))
                rows.append((f"playback 10×, {particles:,} particles, Mass tab: server steps/s",
                             f"{p['server_steps_per_s']:.1f}"))
                rows.append(("  server time, simulated s per wall s",
                             f"{p['server_sim_s_per_s']:.1f}"))
                rows.append((f"  page clock updates/s (over {p['wall_s']:.1f} s)",
                             f"{p['page_clock_updates_per_s']:.1f}"))
                rows.append(("  page time slider, simulated s per wall s",
                             f"{p['page_sim_s_per_s']:.1f}"))
                lat = mass_control_latency(page, s)
                figures.append((f"noise model → cloud redraw, {particles:,} particles (median)",
                                1000 * statistics.median(lat), "ms"))
                rows.append((f"noise model → cloud redraw, {particles:,} particles, median of "
                             f"{len(lat)}", f"{1000 * statistics.median(lat):.0f} ms (min "
                             f"{1000 * min(lat):.0f}, max {1000 * max(lat):.0f})"))
        finally:
            app.stop()
    w = max(len(k) for k, _ in rows)
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"Chromium {CHROMIUM} headless, software WebGL (SwiftShader), {SAMPLE}; "
          f"{os.cpu_count()} CPUs, load average {load}")
    for k, v in rows:
        print(f"{k:<{w}}  {v}")
    for name, value, unit in figures:
        record("browser", name, value, unit)


if __name__ == "__main__":
    main()
