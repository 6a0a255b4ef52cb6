"""Every panel reads at 1366×768, on three bundled files (a terminal area, a climb without a
typecode, a recorded A320 climb) in one page, the tab switched from file to file: each tab's
first plot above the fold, no title or tick label cut by its plot, every plot keyed, no "--"
hover legend. The screenshots of each tab go where VIZ_APP_PANEL_SHOTS says (CI keeps them as
artefacts)."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.conftest import SAMPLES, in_air_c550, reversed_sample
from tests.viz_app.browser.chromium import chromium_page, wait_until
from tests.viz_app.browser.panel_probe import INIT_JS, plots, tabs_top
from tests.viz_app.conftest import args_for
from viz_app.server.serve import App, build_app
from viz_app.session.session import Session

pytestmark = [pytest.mark.browser, pytest.mark.usefixtures("browser_ok")]

WIDTH, HEIGHT = 1366, 768
SEEN_PX = 120  # of the first plot that must lie above the fold
TABS_MAX_PX = 450  # where the tabs may start at most (they started at 700 with every box open)
FILES = [("sample.csv", None), ("climb_BAW3AK_LFBO.csv", "A320"), ("climb_fuelflow_a320.csv", None)]
SHOTS_ENV = "VIZ_APP_PANEL_SHOTS"


def _shot(page, name: str) -> None:
    d = os.environ.get(SHOTS_ENV)
    if d:
        Path(d).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(d) / f"panels-{name}.png"), timeout=120_000)


def _ready(app: App, old: Session | None, name: str, aircraft: str | None) -> Session:
    """The tab's session on ``name`` once its wind and mass runs are done."""
    wait_until(lambda: app.sessions and (s := next(iter(app.sessions.values()))) is not old
               and s.app.flight.path.name == name, timeout=180)
    s = next(iter(app.sessions.values()))
    if aircraft is not None and s.mass.runner.aircraft is None:
        with s.lock:
            s.mass.choice.aircraft.value = aircraft  # as the page's dropdown would
    wait_until(lambda: s.wind.estimate is not None and s.mass.runner.done, timeout=180)
    return s


def test_every_tab_reads_at_1366x768() -> None:
    first = FILES[0][0]
    app = build_app(args_for(SAMPLES / first, particles=2000))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=WIDTH, height=HEIGHT,
                           init_script=INIT_JS) as page:
            problems: list[str] = []
            s = None
            for name, aircraft in FILES:
                if s is not None:  # the tab switched to the next file, as its dropdown does
                    app.switch_file(s.client, name)
                s = _ready(app, s, name, aircraft)
                time.sleep(1.0)
                # the panel settles as the last GUI messages arrive: its layout once settled
                try:
                    wait_until(lambda: (t := tabs_top(page)) is not None and t <= TABS_MAX_PX,
                               timeout=20)
                except AssertionError:
                    _shot(page, f"{Path(name).stem}-tabs-low")
                    raise AssertionError(f"{name}: the tabs start at {tabs_top(page)} px") from None
                for label in ("Wind", "Mass", "Compare", "Learn"):
                    page.get_by_role("tab", name=label, exact=True).click()
                    time.sleep(1.5)  # the tab's plots draw
                    shown = plots(page)
                    _shot(page, f"{Path(name).stem}-{label}")
                    if label != "Compare":  # nothing to compare before A is pinned: no plot
                        assert shown, f"{name}, {label}: no plot shown"
                        top = min(p["top"] for p in shown)
                        assert top <= HEIGHT - SEEN_PX, f"{name}, {label}: first plot at {top}"
                    problems += [f"{name}, {label}, {p['title'][:40]!r}: {x}" for p in shown
                                 for x in p["probs"]]
            assert not problems, "; ".join(problems)
    finally:
        app.stop()


def _mass_tab_reads(path: Path, particles: int, ready: Callable[[Session], bool], shot: str,
                    *texts: str) -> None:
    """Once ``ready``, the Mass tab shows each of ``texts`` and its cloud starts above the
    fold."""
    app = build_app(args_for(path, particles=particles))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=WIDTH, height=HEIGHT,
                           init_script=INIT_JS) as page:
            wait_until(lambda: app.sessions, timeout=180)
            s = next(iter(app.sessions.values()))
            wait_until(lambda: ready(s), timeout=180)
            time.sleep(1.5)  # the status reaches the page
            page.get_by_role("tab", name="Mass", exact=True).click()
            time.sleep(1.5)
            _shot(page, shot)
            assert all(page.get_by_text(text).count() >= 1 for text in texts), texts
            shown = plots(page)
            assert shown and min(p["top"] for p in shown) <= HEIGHT - SEEN_PX
    finally:
        app.stop()


def test_the_mass_tab_reads_when_the_posterior_answers(tmp_path: Path) -> None:
    """A climb first seen in the air: the status starts with the segment posterior's answer
    and the particle filter's beside it, here with the warning that 2,000 particles are too
    few for the segment; the cloud still starts above the fold at 1366×768. Six minutes of
    it, whose pieces agree: the whole climb's answer, the same."""
    in_air_c550(tmp_path, 90)
    def posterior_answers(s: Session) -> bool:  # and the whole climb's was asked (one piece)
        r = s.mass.runner
        return r.answer() is not None and (r.climb is not None or r.climb_note.startswith("no "))

    _mass_tab_reads(tmp_path / "air.csv", 2000, posterior_answers, "in-air-Mass",
                    "(segment posterior)", "too few particles for this segment")
    in_air_c550(tmp_path, 370, "air6.csv", fuel_burn=True)  # at the tab's default count
    _mass_tab_reads(tmp_path / "air6.csv", 100_000,
                    lambda s: s.mass.runner.answered_by() == "whole climb posterior",
                    "in-air-whole-Mass", "3 pieces agree")


def test_the_mass_tab_reads_when_the_model_does_not_fit(tmp_path: Path) -> None:
    """The sample with its altitudes reversed in time: the status's warning is on the page and
    the cloud still starts above the fold at 1366×768."""
    _mass_tab_reads(reversed_sample(tmp_path), 100_000, lambda s: s.mass.runner.done,
                    "misfit-Mass", "the model does not fit its data")
