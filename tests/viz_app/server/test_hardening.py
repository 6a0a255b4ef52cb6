"""The server against pages from elsewhere, a wide --host, and tabs that come and go.

- A websocket handshake with a foreign ``Origin`` is refused (HTTP 403) before any session is
  built; the server's own origin and listed ``--allow-origin`` pages are accepted.
- ``--host 0.0.0.0`` prints who can connect and the address they would use.
- Memory: a real ``viz-app`` process, tabs opened and closed in cycles; its resident memory
  after the tabs close returns near the level after the first cycle (glibc arenas were
  keeping about 100 MB per cycle of three tabs before the arena cap and trimming; with
  them the level stays within a few MB).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator

import pytest
import viser
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect as ws_connect

from tests.conftest import ROOT, SAMPLES
from tests.viz_app.conftest import args_for, free_port, wait_for
from tests.viz_app.fake_client import FakeClient
from viz_app.server.origin import OriginPolicy
from viz_app.server.serve import App, build_app, exposure_warning, reachable_url


@pytest.fixture(scope="module")
def small_app() -> Iterator[App]:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=500,
                             allow_origin=["http://proxy.example:8443"]))
    yield app
    app.stop()


def _handshake(port: int, origin: str | None, host: str = "127.0.0.1") -> None:
    """A websocket handshake to the local server, sending ``Host: host:port``."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
    ws = ws_connect(f"ws://{host}:{port}", sock=sock,
                    subprotocols=[f"viser-v{viser.__version__}"],
                    additional_headers={"Origin": origin} if origin else None, open_timeout=10)
    ws.close()


def test_foreign_origin_is_refused_own_and_listed_accepted(small_app: App) -> None:
    port = small_app.port
    before = set(small_app.sessions)
    for origin in ("http://evil.example", f"http://evil.example:{port}",
                   f"http://localhost:{port + 1}", "null"):
        with pytest.raises(InvalidStatus) as err:
            _handshake(port, origin)
        assert err.value.response.status_code == 403
    # DNS rebinding: a foreign name that resolves to 127.0.0.1 sends a matching Host
    with pytest.raises(InvalidStatus):
        _handshake(port, f"http://rebind.example:{port}", host="rebind.example")
    assert small_app.origins.refused >= 5
    time.sleep(0.3)
    assert set(small_app.sessions) == before  # no session was built for any of them
    _handshake(port, f"http://127.0.0.1:{port}")
    _handshake(port, f"http://localhost:{port}", host="localhost")
    _handshake(port, "http://proxy.example:8443")


def test_origin_policy_of_a_wildcard_host_knows_this_machine() -> None:
    policy = OriginPolicy("0.0.0.0")
    name = socket.gethostname().lower()
    ok = {"Origin": f"http://{name}:8080", "Host": f"{name}:8080"}
    assert policy.accepts(ok)
    assert not policy.accepts({"Origin": "http://evil.example:8080", "Host": f"{name}:8080"})
    assert not policy.accepts({"Origin": f"http://{name}:9999", "Host": f"{name}:8080"})


def test_wide_host_warns_and_names_the_reachable_address() -> None:
    assert exposure_warning("127.0.0.1", 8080) is None
    assert exposure_warning("localhost", 8080) is None
    text = exposure_warning("0.0.0.0", 8080)
    assert text is not None and "warning" in text and "every machine" in text
    url = reachable_url("0.0.0.0", 8080)
    assert "0.0.0.0" not in url and url in text
    assert reachable_url("127.0.0.1", 9000) == "http://localhost:9000"


def _rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs /proc")
def test_memory_returns_after_tabs_close(tmp_path) -> None:
    port = free_port()
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    env.pop("MALLOC_ARENA_MAX", None)  # the program must set what it needs itself
    log = tmp_path / "server.log"
    with log.open("w") as out:
        proc = subprocess.Popen([sys.executable, "-m", "viz_app.cli", "--flight",
                                 str(SAMPLES / "sample.csv"), "--port", str(port),
                                 "--particles", "2000"], cwd=ROOT, env=env, stdout=out,
                                stderr=subprocess.STDOUT, text=True)
    try:
        wait_for(lambda: "ready in" in log.read_text() or proc.poll() is not None, 120)
        assert proc.poll() is None, log.read_text()
        closed = []
        for _ in range(3):
            clients = [FakeClient(port) for _ in range(3)]
            wait_for(lambda cs=clients: all(c.received > 10 for c in cs), 60)
            time.sleep(1.5)  # the sessions build and their filters run
            for c in clients:
                c.close()
            time.sleep(2.5)  # the server trims a second after the last tab left
            closed.append(_rss_mb(proc.pid))
        # the first cycle loads what every later tab shares (openap tables, caches)
        growth = closed[-1] - closed[0]
        assert growth < 40.0, f"resident MB after each cycle: {closed}"
    finally:
        proc.terminate()
        proc.wait(timeout=20)
