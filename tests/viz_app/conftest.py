"""Fixtures shared by the app's tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.viz_app.ports import free_port


@pytest.fixture(scope="module")
def server() -> Iterator[object]:
    """A real viser server on a free loopback port, for panels that set plot data."""
    import viser

    srv = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield srv
    srv.stop()
