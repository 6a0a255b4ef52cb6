"""The local Dask cluster of ``viz-app estimate --flight FOLDER`` and ``viz-app reproduce``
listens on the loopback only, its HTTP servers included."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("dask.distributed")

from reproduce.runner import dask_client

LISTEN = "0A"


def _listening() -> set[tuple[str, str]]:
    """(local address, port) of the listening TCP sockets of this machine, IPv4 and IPv6."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == LISTEN:
                found.add(tuple(fields[1].split(":")))
    return found


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc/net")
def test_every_server_of_the_cluster_is_on_the_loopback() -> None:
    before = _listening()
    with dask_client(None, 1) as client:
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        opened = _listening() - before
    loopback = {"0100007F", "00000000000000000000000001000000"}  # 127.0.0.1, ::1
    assert opened, "the cluster opened no socket: the check would see nothing"
    assert {host for host, _ in opened} <= loopback, opened
