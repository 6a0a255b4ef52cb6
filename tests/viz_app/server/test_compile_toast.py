"""While numba compiles (the first run after an install), every tab shows a note that says so
(``viz_app.server.compile_toast``), a tab that opens meanwhile too, and the note goes once the
compiles are over."""

from __future__ import annotations

import time

import numba

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, wait_for
from tests.viz_app.fake_client import FakeClient
from viz_app.server.compile_toast import QUIET_S
from viz_app.server.serve import build_app


def _until_quiet(toast, quiet_s: float = 3.0, timeout_s: float = 300.0) -> None:
    """Until no compile has begun for ``quiet_s`` and the note is gone."""
    end = time.monotonic() + timeout_s
    seen, since = toast.watch.compiles, time.monotonic()
    while time.monotonic() < end:
        if toast.watch.compiles != seen or toast.watch.compiling:
            seen, since = toast.watch.compiles, time.monotonic()
        elif time.monotonic() - since > quiet_s and not toast.showing:
            return
        time.sleep(0.05)
    raise AssertionError("the tab's filters kept compiling")


def test_every_tab_is_told_while_the_filters_compile(capsys) -> None:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=500))
    first = second = None
    try:
        first = FakeClient(app.port)
        wait_for(lambda: len(app.sessions) == 1, 120)
        toast = app.compile_toast
        _until_quiet(toast)  # on a fresh install the tab's own filters compile first

        @numba.njit
        def fresh(x):  # not compiled yet: the call compiles it
            return x + 1

        assert fresh(1) == 2
        (tab,) = app.sessions
        assert toast.showing == {tab}  # shown while it compiled, kept over the quiet gap
        wait_for(lambda: not toast.showing, QUIET_S + 10)

        toast.watch.start()  # a compile that lasts while a second tab opens
        second = FakeClient(app.port)
        wait_for(lambda: len(app.sessions) == 2, 120)
        assert toast.showing == frozenset(app.sessions)  # both tabs, the new one included
        toast.watch.end()
        time.sleep(QUIET_S / 3)
        assert toast.showing == frozenset(app.sessions)  # a gap between compiles: it stays
        wait_for(lambda: not toast.showing, QUIET_S + 10)
    finally:
        for c in (first, second):
            if c is not None:
                c.close()
        app.stop()
    assert "viz-app: compiling the filters for this machine" in capsys.readouterr().out
