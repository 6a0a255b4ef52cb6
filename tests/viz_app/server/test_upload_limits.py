"""Uploads within the memory budget, and typed values outside a control's range, over the
websocket of a real viser server (the server runs in this process: its memory is this
process's resident memory).

- A transfer declared as 300 MB is refused at its start: its 600 parts, all sent, are never
  stored (memory within 100 MB of before), and a second tab's slider keeps applying meanwhile.
- A transfer declared as 1,000 parts whose bytes pass its declared size is dropped at once
  (the rest of its 512 MB is not stored); one that stops sending is dropped after
  ``VIZ_APP_UPLOAD_IDLE_S`` (1 s here); both freed.
- A refused upload gets the app's refusal only: the browser's upload notice is removed and never
  acknowledged as finished (viser's green "File uploaded successfully"), and the upload counter
  does not move, and the button that kept its bytes is replaced; an accepted one is
  acknowledged once read, numbered next, its notice removed (the tab is rebuilt on it).
- A value typed outside a box's range is refused before viser keeps it: the box is put back, the
  notice names the range, the log has one line and no traceback.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections.abc import Iterator
from typing import Any

import msgspec
import psutil
import pytest
import zstandard
from viser._messages import FileTransferPart, FileTransferStartUpload, GuiUpdateMessage

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, connect, wait_for
from tests.viz_app.fake_client import FakeClient
from viz_app.server.memory import trim_now
from viz_app.server.serve import App, build_app
from viz_app.session.session import Session

MB = 1 << 20
CLIMB = "climb_BAW3AK_LFBO.csv"


class Recorder(FakeClient):
    """A fake tab that keeps every message the server sends it (decoded)."""

    def __init__(self, port: int) -> None:
        self.messages: list[dict[str, Any]] = []
        super().__init__(port)

    def _drain(self) -> None:
        unzip = zstandard.ZstdDecompressor()
        try:
            while True:
                raw = self.ws.recv()
                assert isinstance(raw, bytes)
                size, packed = (int.from_bytes(raw[i:i + 8], "little") for i in (0, 8))
                inner = unzip.decompress(raw[16:16 + packed], max_output_size=size)
                self.messages += msgspec.msgpack.decode(inner)["messages"]
                self.received += 1
        except Exception:
            return

    def of(self, kind: str, **fields: Any) -> list[dict[str, Any]]:
        return [m for m in list(self.messages) if m["type"] == kind
                and all(m.get(k) == v for k, v in fields.items())]


def send(client: FakeClient, message: Any) -> None:
    client.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))


def rss() -> int:
    return psutil.Process().memory_info().rss


class PeakRss:
    """The largest resident memory seen every 10 ms while the block runs."""

    def __enter__(self) -> PeakRss:
        self.peak, self._stop = rss(), threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()
        return self

    def _sample(self) -> None:
        while not self._stop.wait(0.01):
            self.peak = max(self.peak, rss())

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    a = build_app(args_for(SAMPLES / "sample.csv", particles=500))
    yield a
    a.stop()


def recorded_tab(app: App) -> tuple[Recorder, Session]:
    tab, session = connect(app, Recorder)
    assert isinstance(tab, Recorder)
    return tab, session


@pytest.fixture(scope="module")
def tabs(app: App) -> Iterator[tuple[Recorder, Session, FakeClient, Session]]:
    """The uploading tab (its messages recorded) and a second tab."""
    a, sa = recorded_tab(app)
    b, sb = connect(app)
    yield a, sa, b, sb
    a.close()
    b.close()


@pytest.fixture
def own_tab(app: App) -> Iterator[tuple[Recorder, Session]]:
    """A recorded tab for one test (it leaves, or is switched to another file)."""
    a, sa = recorded_tab(app)
    yield a, sa
    a.close()


def button(app: App, s: Session) -> str:
    return app.choices[s.client.client_id].upload._impl.uuid


def stream(client: FakeClient, component: str, declared: int, parts: int, part_bytes: int,
           sent: int | None = None, name: str = "big.csv") -> str:
    """A file transfer as viser's browser sends it (start, then parts); its uuid."""
    tid = str(uuid.uuid4())
    send(client, FileTransferStartUpload(component, tid, name, "text/csv", parts, declared))
    chunk = bytes(part_bytes)
    for i in range(parts if sent is None else sent):
        send(client, FileTransferPart(component, tid, i, chunk))
    return tid


def upload(client: FakeClient, component: str, data: bytes, name: str) -> str:
    """A whole file sent in the browser's 512 KiB parts."""
    tid, step = str(uuid.uuid4()), 512 << 10
    parts = [data[i:i + step] for i in range(0, len(data), step)]
    send(client, FileTransferStartUpload(component, tid, name, "text/csv", len(parts), len(data)))
    for i, p in enumerate(parts):
        send(client, FileTransferPart(component, tid, i, p))
    return tid


def moving_slider(client: FakeClient, s: Session, done: threading.Event) -> list[float]:
    """R_alt of tab ``s`` moved until ``done``: for each value sent before ``done``, the
    seconds until the server had it and answered a ping (its event loop free); the last one
    then reruns the wind filter."""
    r_alt, took, v = s.wind.controls.r_alt, [], 1.0
    while not done.is_set():
        v = 1.0 + (v % 8.0)
        t0 = time.perf_counter()
        send(client, GuiUpdateMessage(r_alt._impl.uuid, {"value": v}))
        wait_for(lambda v=v: r_alt.value == v, timeout=10)
        assert client.ws.ping().wait(10)
        took.append(time.perf_counter() - t0)
        time.sleep(0.02)
    wait_for(lambda: s.wind.settings.r_alt == v, timeout=30)
    return took


def while_moving(b: FakeClient, sb: Session, work: Any) -> list[float]:
    """``work()`` while the second tab moves its slider; the seconds each move took."""
    done, took = threading.Event(), []
    mover = threading.Thread(target=lambda: took.extend(moving_slider(b, sb, done)))
    mover.start()
    try:
        time.sleep(0.1)  # moving already
        work()
    finally:
        done.set()
        mover.join(timeout=60)
    return took


def finished_acks(a: Recorder, tid: str) -> list[dict[str, Any]]:
    """Acknowledgements the browser reads as "File uploaded successfully"."""
    return [m for m in a.of("FileTransferPartAck", transfer_uuid=tid)
            if m["total_bytes"] >= 0 and m["transferred_bytes"] >= m["total_bytes"]]


def ended_in_browser(a: Recorder, tid: str, accepted: bool = False) -> bool:
    """The browser's upload notice removed and its button given back (refused: by an
    acknowledgement that never reads as finished)."""
    return bool(a.of("RemoveNotificationMessage", uuid=f"upload-{tid}")) and (
        accepted or bool(a.of("FileTransferPartAck", transfer_uuid=tid, total_bytes=-1)))


def held(app: App, s: Session) -> int:
    """Bytes of transfer parts viser holds for tab ``s``."""
    states = s.client.gui._current_file_upload_states
    return sum(len(p) for st in list(states.values()) for p in list(st["parts"].values()))


def test_a_300_mb_upload_is_refused_at_its_start(app: App, tabs) -> None:
    a, sa, b, sb = tabs
    uploads = app.library._uploads
    trim_now()
    before = rss()
    tids: list[str] = []
    fc = app.choices[sa.client.client_id]
    with PeakRss() as peak:
        took = while_moving(b, sb, lambda: tids.append(stream(
            a, button(app, sa), 300 * MB, 600, 512 << 10)))
        wait_for(lambda: fc.last_notice.startswith("Upload refused: big.csv"), timeout=30)
    # (held whole, the 300 MB would be seen here: 632 MB more, measured without the checks)
    assert peak.peak - before < 100 * MB, f"{(peak.peak - before) / MB:.0f} MB more"
    assert rss() - before < 100 * MB
    assert fc.last_notice == ("Upload refused: big.csv: 314,572,800 bytes, over the upload "
                              "limit of 67,108,864 (VIZ_APP_MAX_UPLOAD_BYTES)")
    assert held(app, sa) == 0 and app.uploads.arriving() == 0
    wait_for(lambda: ended_in_browser(a, tids[0]), timeout=10)
    # the other tab's slider applied all along
    assert len(took) >= 2 and max(took) < 2.0, took
    # the refusal only: no "File uploaded successfully", the counter as it was, the tab on its file
    assert not finished_acks(a, tids[0])
    assert app.library._uploads == uploads and app.sessions[sa.client.client_id] is sa


def test_a_1000_part_transfer_past_its_declared_size_is_dropped_at_once(app: App, tabs) -> None:
    a, sa, b, sb = tabs
    trim_now()
    before = rss()
    tids: list[str] = []
    with PeakRss() as peak:
        # 1,000 parts of 16 KiB declared (16 MB), 1,000 parts of 512 KiB sent (512 MB)
        took = while_moving(b, sb, lambda: tids.append(stream(
            a, button(app, sa), 1000 * 16 << 10, 1000, 512 << 10)))
        wait_for(lambda: held(app, sa) == 0, timeout=30)
    # (held, the 512 MB would be seen here: 1,017 MB more, measured without the checks)
    assert peak.peak - before < 100 * MB, f"{(peak.peak - before) / MB:.0f} MB more"
    wait_for(lambda: ended_in_browser(a, tids[0]), timeout=10)
    notice = app.choices[sa.client.client_id].last_notice
    assert notice == ("Upload refused: big.csv: more than the 16,384,000 bytes it announced; "
                      "dropped after 16,777,216")
    assert held(app, sa) == 0 and app.uploads.arriving() == 0
    assert len(took) >= 2 and max(took) < 2.0, took
    assert not finished_acks(a, tids[0])


def test_a_transfer_that_stops_sending_times_out(app: App, tabs,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    a, sa, b, sb = tabs
    monkeypatch.setenv("VIZ_APP_UPLOAD_IDLE_S", "1")
    trim_now()
    before = rss()
    # 1,000 parts declared, 999 sent: never finished
    tid = stream(a, button(app, sa), 1000 * 32 << 10, 1000, 32 << 10, sent=999)
    wait_for(lambda: held(app, sa) == 999 * 32 << 10, timeout=10)
    took = while_moving(b, sb, lambda: wait_for(lambda: ended_in_browser(a, tid), timeout=5))
    assert app.choices[sa.client.client_id].last_notice == (
        "Upload refused: big.csv: no part for 1 s (VIZ_APP_UPLOAD_IDLE_S); dropped after "
        "32,735,232 of 32,768,000 bytes")
    assert held(app, sa) == 0 and app.uploads.arriving() == 0
    time.sleep(1.2)  # the freed pages are given back a second after the drop
    assert rss() - before < 100 * MB
    assert len(took) >= 2 and max(took) < 2.0, took
    assert not finished_acks(a, tid)
    # a part after the drop is not stored
    send(a, FileTransferPart(button(app, sa), tid, 999, bytes(32 << 10)))
    time.sleep(0.2)
    assert held(app, sa) == 0


def test_a_typed_value_outside_its_range_is_refused_without_a_traceback(
        app: App, tabs, caplog: pytest.LogCaptureFixture) -> None:
    a, sa, _b, _sb = tabs
    caplog.set_level(logging.INFO)
    boxes = [  # (handle, value typed, what the notice says)
        (sa.wind.controls.r_alt, 1e5, "R_alt = 100000.0 is outside 0.01..10000.0"),
        (sa.wind.controls.r_alt_log, 9, "log₁₀ R_alt = 9.0 is outside -2.0..4.0"),
        (sa.wind.controls.q_log, 3, "log₁₀ Q = 3.0 is outside -7.0..-1.0"),
        (sa.learn.widgets.sliders["p0"], 4100, "P₀ (m/s)² = 4100.0 is outside 0.5..400.0"),
        (sa.mass.controls.seed, 2**40, "Seed = 1099511627776 is outside 0..2147483647"),
        (sa.playback.controls.time_slider, -5, "Time (s) = -5 is outside 0.."),
        (sa.wind.controls.q, float("nan"), "Q = nan is outside 0.0..0.1"),
        (sa.wind.controls.alpha, "lots", "α (per NM) = 'lots' is not a number"),
    ]
    kept = [h.value for h, _, _ in boxes]
    for h, value, _ in boxes:
        send(a, GuiUpdateMessage(h._impl.uuid, {"value": value}))
    wait_for(lambda: all(a.of("GuiUpdateMessage", uuid=h._impl.uuid, updates={"value": v})
                         for (h, _, _), v in zip(boxes, kept, strict=True)), timeout=10)
    assert [h.value for h, _, _ in boxes] == kept  # never stored
    def shown() -> list[str]:
        return [m["props"]["body"] for m in a.of("NotificationShowMessage")
                if m["props"]["title"] == "Not applied"]

    wait_for(lambda: all(any(body.startswith(says) for body in shown())
                         for _, _, says in boxes), timeout=10)
    assert "refused: R_alt = 100000.0 is outside 0.01..10000.0" in caplog.messages
    assert not [r for r in caplog.records if r.exc_info or r.levelno >= logging.WARNING
                or "Traceback" in r.getMessage() or " failed" in r.getMessage()]
    # a value inside the range still applies
    send(a, GuiUpdateMessage(sa.wind.controls.r_alt._impl.uuid, {"value": 3.0}))
    wait_for(lambda: sa.wind.settings.r_alt == 3.0)


def test_a_value_no_control_offers_is_refused_without_a_traceback(
        app: App, tabs, caplog: pytest.LogCaptureFixture) -> None:
    """What only a client of its own can send: a choice a dropdown does not offer, a
    checkbox's non-boolean, an update of a control's range or state. Never stored, one line
    in the log, the control as it was."""
    a, sa, _b, _sb = tabs
    caplog.set_level(logging.INFO)
    choice = app.choices[next(cid for cid, s in app.sessions.items() if s is sa)]
    forged = [  # (handle, update, what the notice says)
        (sa.playback.controls.speed, {"value": "12345"}, "Speed = '12345' is not one of"),
        (sa.learn.controls.stage, {"value": "nope"}, "Stage = 'nope' is not one of"),
        (sa.learn.controls.question, {"value": "nope"}, "Question = 'nope' is not one of"),
        (sa.mass.choice.target, {"value": "ffffff"}, "Target aircraft = 'ffffff' is not one"),
        (sa.mass.choice.aircraft, {"value": "XXXX"}, "Aircraft type = 'XXXX' is not one of"),
        (choice.own, {"value": "zzz"}, "Own track = 'zzz' is not one of its choices"),
        (choice.file, {"value": "../x.csv"}, "Flight file = '../x.csv' is not one of"),
        (sa.mass.panel.autoscale, {"value": "yes"}, "is not true or false"),
        (sa.mass.controls.seed, {"max": 1e12}, "Seed: max cannot be changed from the page"),
        (sa.mass.controls.noise, {"disabled": False, "value": "n1"}, "disabled cannot be"),
    ]
    kept = [(h.value, getattr(h, "max", None), h.disabled) for h, _, _ in forged]
    for h, update, _ in forged:
        send(a, GuiUpdateMessage(h._impl.uuid, update))

    def shown() -> list[str]:
        return [m["props"]["body"] for m in a.of("NotificationShowMessage")
                if m["props"]["title"] == "Not applied"]

    wait_for(lambda: all(any(says in body for body in shown()) for _, _, says in forged),
             timeout=10)
    assert [(h.value, getattr(h, "max", None), h.disabled) for h, _, _ in forged] == kept
    assert not [r for r in caplog.records if r.exc_info or r.levelno >= logging.WARNING
                or "Traceback" in r.getMessage() or " failed" in r.getMessage()]
    # a choice the dropdown offers still applies
    send(a, GuiUpdateMessage(sa.playback.controls.speed._impl.uuid, {"value": "60×"}))
    wait_for(lambda: sa.playback.speed == 60)


def test_one_transfer_at_a_time_per_tab_and_only_to_upload_buttons(app: App, tabs) -> None:
    a, sa, _b, _sb = tabs
    fc = app.choices[sa.client.client_id]
    # a transfer to a control that is not an upload button is not stored at all
    stream(a, sa.wind.controls.r_alt._impl.uuid, 1 * MB, 2, 512 << 10)
    # parts that do not add up to the declared size, or too many parts declared
    short = stream(a, button(app, sa), 1000, 1, 999, name="short.csv")
    wait_for(lambda: ended_in_browser(a, short))
    assert fc.last_notice == ("Upload refused: short.csv: its parts add up to 999 bytes, not "
                              "the 1,000 it announced")
    dust = stream(a, button(app, sa), 1 * MB, 1000, 1, sent=0, name="dust.csv")
    wait_for(lambda: ended_in_browser(a, dust))
    assert fc.last_notice.endswith("1,000 parts announced for 1,048,576 bytes (at most one per "
                                   "16,384 bytes)")
    assert held(app, sa) == 0
    # one transfer at a time per tab
    first = stream(a, button(app, sa), 4 * MB, 8, 512 << 10, sent=2)
    second = stream(a, button(app, sa), 4 * MB, 8, 512 << 10, sent=2)
    wait_for(lambda: ended_in_browser(a, second))
    assert fc.last_notice.endswith("this tab is already sending a file; wait for it to finish")
    assert not ended_in_browser(a, first) and held(app, sa) == 2 * 512 << 10
    a.close()  # the tab leaves: its transfer goes (the last test of these tabs)
    wait_for(lambda: app.uploads.arriving() == 0)


def test_a_refused_upload_shows_only_the_refusal_and_keeps_the_count(app: App, own_tab) -> None:
    a, sa = own_tab
    uploads = app.library._uploads
    tid_button, old_order = button(app, sa), app.choices[sa.client.client_id].upload.order
    tid = upload(a, tid_button, b"\x00\xff" * 5000, "evil.csv")
    wait_for(lambda: ended_in_browser(a, tid))
    fc = app.choices[sa.client.client_id]
    assert fc.last_notice.startswith("Upload refused: evil.csv: ")
    assert not finished_acks(a, tid)  # held back, then replaced by the removal
    assert app.library._uploads == uploads and app.sessions[sa.client.client_id] is sa
    # the button that kept the refused bytes is gone, a new one in its place
    wait_for(lambda: fc.upload._impl.uuid != tid_button)
    assert fc.upload.order == old_order
    assert tid_button not in sa.client.gui._gui_input_handle_from_uuid
    # the next good upload is acknowledged as finished and numbered next
    good = upload(a, button(app, sa), (SAMPLES / CLIMB).read_bytes(), "mine.csv")
    wait_for(lambda: app.sessions.get(sa.client.client_id) not in (None, sa), timeout=60)
    new = app.sessions[sa.client.client_id]
    assert new.app.flight.path.name == "mine.csv"
    assert app.choices[sa.client.client_id].name == f"mine.csv (upload {uploads + 1})"
    assert finished_acks(a, good) and ended_in_browser(a, good, accepted=True)
