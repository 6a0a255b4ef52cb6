"""A tab can only slow itself: a browser that never answers does not stall the other tabs.

The clicks and slider moves travel as real websocket messages from fake clients, so viser runs
their callbacks on its shared worker pool as it does for a browser. A fake client never sends
the picture a Screenshot asks for: before, each click held one of viser's 32 workers forever,
and a second tab's slider was never applied.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import msgspec.msgpack
import pytest
from viser._messages import GuiUpdateMessage

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, connect, wait_for
from viz_app.server.serve import App, build_app


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    a = build_app(args_for(SAMPLES / "sample.csv", particles=500))
    yield a
    a.stop()


def _send(client, handle, value) -> None:
    msg = GuiUpdateMessage(handle._impl.uuid, {"value": value})
    client.ws.send(msgspec.msgpack.encode(msg.as_serializable_dict()))


def test_a_client_that_never_answers_does_not_stall_another(app: App) -> None:
    (silent, s1), (other, s2) = connect(app), connect(app)
    try:
        for _ in range(40):  # more clicks than viser has workers
            _send(silent, s1.exports.controls.screenshot, True)
        time.sleep(0.5)
        _send(other, s2.wind.controls.alpha, 2.0)
        wait_for(lambda: s2.wind.settings.alpha == 2.0, timeout=15)
        # a new tab still gets its controls
        third, s3 = connect(app)
        third.close()
        assert s3 is not None
    finally:
        silent.close()
        other.close()


def test_a_screenshot_wait_ends_and_a_refused_value_is_reverted(app: App) -> None:
    silent, s = connect(app)
    try:
        t = time.monotonic()
        with pytest.raises(TimeoutError):
            s.exports.screenshot(timeout_s=0.5)
        assert time.monotonic() - t < 5.0
        # R_alt = 0 would make S singular: refused, and the control shows the value in use
        before = s.wind.settings.r_alt
        _send(silent, s.wind.controls.r_alt, 0.0)
        time.sleep(1.0)  # the refusal runs (a change sent with it would be reverted with it)
        assert s.wind.controls.r_alt.value == before  # reverted in its control
        assert s.wind.settings.r_alt == before
        _send(silent, s.wind.controls.alpha, 1.5)  # a later change is not blocked
        wait_for(lambda: s.wind.settings.alpha == 1.5, timeout=10)
    finally:
        silent.close()
