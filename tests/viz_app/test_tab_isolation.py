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
from tests.viz_app.test_session import args_for, connect, wait_for
from viz_app.server import App, build_app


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
            _send(silent, s1.shot_button, True)
        time.sleep(0.5)
        _send(other, s2.alpha, 2.0)
        wait_for(lambda: s2.settings.alpha == 2.0, timeout=15)
        # a new tab still gets its controls
        third, s3 = connect(app)
        third.close()
        assert s3 is not None
    finally:
        silent.close()
        other.close()
