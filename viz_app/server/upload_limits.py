"""Uploads within the memory budget: viser's file transfers checked as their parts arrive.

viser (1.1) keeps every part of an upload (``add_upload_button``) in memory until the part
count the browser declared has arrived, and only then does the app see the file and compare it
with ``VIZ_APP_MAX_UPLOAD_BYTES``: a 300 MB upload raised the server from 458 to 1,060 MB, and a
transfer declared as 1,000 parts and never finished held about 1 GB until its tab closed.
:class:`UploadGate` decides for the transfers to every GUI the server checks (the server's and
each tab's, :mod:`viz_app.server.checked_gui`), on the server's event loop, before viser stores
a part:

- *At the start* (``FileTransferStartUpload``, which declares the size and the part count) a
  transfer is refused, and none of its parts is ever stored, when its size is over the cap, its
  parts would average under ``MIN_PART_BYTES``, the tab already has a transfer arriving, or the
  transfers arriving on the whole server would hold more than ``IN_FLIGHT_CAPS`` caps.
- *While parts arrive*: once the bytes received pass the declared size (itself within the
  cap) the transfer is dropped at once and its parts freed; so is one whose parts, all in, do
  not add up to the declared size.
- *Unfinished*: a transfer that gets no part for ``VIZ_APP_UPLOAD_IDLE_S`` seconds (default
  30, an environment variable like the cap: :mod:`viz_app.shared.flight_library`) is dropped
  and freed.
- *What the tab sees*: a refused transfer gets the app's red refusal only. The browser's
  "Uploading…" notice is removed and its upload button given back (an acknowledgement that
  never reads as finished), so viser's green "File uploaded successfully" is not shown. For a
  button whose callback settles the file (:meth:`UploadGate.expect_verdict`; the Flight
  folder's), the acknowledgement of the last part, which is what turns that notice green, is
  held until the app has read the file (:meth:`UploadGate.settle`); then the notice is removed
  either way, since the app's own notices say what follows (its refusal, or the file opening:
  the tab is rebuilt at once, which would leave viser's notice spinning), and the held
  acknowledgement (accepted) or the one that never reads as finished (refused) gives the button
  back.

Dropped parts go back to the system with :func:`viz_app.server.memory.release_freed_memory`.
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import threading
import time
from collections.abc import Callable
from contextlib import AbstractContextManager
from typing import Any, Protocol, runtime_checkable

from core import file_cap
from viz_app.server.memory import release_freed_memory
from viz_app.shared.flight_library import UPLOAD_CAP, UPLOAD_IDLE, upload_idle_s

log = logging.getLogger("viz_app")

MIN_PART_BYTES = 16 << 10  # declared parts must average this much (viser's browser sends 512 KiB)
IN_FLIGHT_CAPS = 2  # all transfers arriving at once hold at most this many upload caps

Refused = Callable[[int, str, str], None]  # (client id, file name as sent, reason)


@runtime_checkable
class Seam(Protocol):
    """What the gate reads and does in a checked GUI (:class:`viz_app.server.checked_gui.
    CheckedGui`)."""

    def is_upload_button(self, uuid: str) -> bool: ...

    def uuid_of(self, handle: object) -> str | None: ...

    def parts_held(self, transfer: str) -> dict[int, bytes] | None: ...

    def drop_transfer(self, transfer: str) -> None: ...

    def holding_acks(self, transfer: str, into: list[Any]) -> AbstractContextManager[None]: ...

    def end_upload(self, client_id: int, component: str, transfer: str,
                   acks: list[Any] | None) -> None: ...


@dataclasses.dataclass
class _Transfer:
    gui: Seam
    client_id: int
    component: str
    uuid: str
    filename: str
    declared: int
    parts: int
    received: int = 0
    last: float = dataclasses.field(default_factory=time.monotonic)
    held: list[Any] = dataclasses.field(default_factory=list)  # the last part's acknowledgement


class UploadGate:
    """The server's file transfers, kept within the upload cap (see the module docstring).

    ``refused(client_id, filename, reason)`` tells the tab why its file was not taken."""

    def __init__(self, refused: Refused) -> None:
        upload_idle_s()  # a bad VIZ_APP_UPLOAD_IDLE_S: ParameterError before the server serves
        self._refused = refused
        self._lock = threading.Lock()
        self._live: dict[tuple[int, str], _Transfer] = {}  # (client, transfer): arriving
        self._settling: dict[tuple[int, str], _Transfer] = {}  # (client, button): being read
        self._verdicts: dict[str, int] = {}  # button → its tab, for a callback that settles
        self.dropped = 0  # transfers refused or dropped (tests)

    # --- what the app tells ---------------------------------------------------------------------

    def expect_verdict(self, client_id: int, gui: object, button: object) -> None:
        """``button`` (of ``gui``, in the tab ``client_id``) has a callback that calls
        :meth:`settle` for each file."""
        uuid = gui.uuid_of(button) if isinstance(gui, Seam) else None
        if uuid is not None:
            with self._lock:
                self._verdicts[uuid] = client_id

    def settle(self, client_id: int, gui: object, button: object, accepted: bool) -> bool:
        """The app has read the file ``client_id`` sent with ``button`` of ``gui`` (any thread;
        before it rebuilds the tab on an accepted one): the browser's notice removed, the
        button given back. False when no transfer waited for it (a second call, a file given
        in tests)."""
        uuid = gui.uuid_of(button) if isinstance(gui, Seam) else None
        with self._lock:
            t = self._settling.pop((client_id, uuid), None) if uuid is not None else None
        if t is None:
            return False
        t.gui.end_upload(t.client_id, t.component, t.uuid, t.held if accepted else None)
        return True

    def forget(self, client_id: int) -> None:
        """A tab closed: its transfers go (viser drops their parts too)."""
        with self._lock:
            for d in (self._live, self._settling):
                for key in [k for k in d if k[0] == client_id]:
                    del d[key]
            for uuid in [u for u, c in self._verdicts.items() if c == client_id]:
                del self._verdicts[uuid]

    def arriving(self, client_id: int | None = None) -> int:
        """Transfers arriving now (of ``client_id``; tests)."""
        with self._lock:
            return sum(1 for k in self._live if client_id is None or k[0] == client_id)

    # --- a checked GUI's handlers (on the server's event loop); ``inner``: viser's -------------

    def start(self, gui: Seam, client_id: int, msg: Any, inner: Callable[[], None]) -> None:
        if not gui.is_upload_button(msg.source_component_uuid):
            return  # viser would store parts for any control; only upload buttons take files
        t = _Transfer(gui, client_id, msg.source_component_uuid, msg.transfer_uuid,
                      str(msg.filename), int(msg.size_bytes), int(msg.part_count))
        cap = file_cap(UPLOAD_CAP)
        with self._lock:
            reason = self._start_refusal(t, cap)
            if reason is None:
                self._live[(client_id, t.uuid)] = t
        if reason is not None:
            self._refuse(t, reason)
            return
        idle = upload_idle_s()
        asyncio.get_running_loop().call_later(idle, self._check_idle, client_id, t.uuid, idle)
        # an empty file has no parts: viser finishes it at its start
        self._forward(t, inner, last=t.parts == 0)

    def _start_refusal(self, t: _Transfer, cap: int) -> str | None:
        """Why a transfer declared so is not taken (under ``self._lock``), or None."""
        if t.declared > cap:
            return f"{t.declared:,} bytes, over the upload limit of {cap:,} ({UPLOAD_CAP})"
        if t.declared < 0 or t.parts < 0 or (t.parts == 0) != (t.declared == 0) \
                or t.parts > max(1, -(-t.declared // MIN_PART_BYTES)):
            return (f"{t.parts:,} parts announced for {t.declared:,} bytes (at most one per "
                    f"{MIN_PART_BYTES:,} bytes)")
        if any(k[0] == t.client_id for k in self._live):
            return "this tab is already sending a file; wait for it to finish"
        if sum(x.declared for x in self._live.values()) + t.declared > IN_FLIGHT_CAPS * cap:
            return "the server is receiving other uploads; try again in a moment"
        return None

    def part(self, gui: Seam, client_id: int, msg: Any, inner: Callable[[], None]) -> None:
        with self._lock:
            t = self._live.get((client_id, msg.transfer_uuid))
        if t is None or t.gui is not gui:
            return  # refused, dropped, or not this GUI's (the server's sees every part): not stored
        parts = gui.parts_held(t.uuid)
        if parts is None or msg.source_component_uuid != t.component:
            self._drop(t, None)
            return
        if msg.part_index in parts or not 0 <= msg.part_index < t.parts:
            return  # a repeated or impossible part: viser ignores it too
        t.received += len(msg.content)
        t.last = time.monotonic()
        last = len(parts) == t.parts - 1
        if t.received > t.declared:
            self._drop(t, f"more than the {t.declared:,} bytes it announced; dropped after "
                          f"{t.received:,}")
        elif last and t.received != t.declared:
            self._drop(t, f"its parts add up to {t.received:,} bytes, not the {t.declared:,} "
                          f"it announced")
        else:
            self._forward(t, inner, last=last)

    def _forward(self, t: _Transfer, inner: Callable[[], None], last: bool) -> None:
        """viser's handler. ``last``: the call that completes the file, handing it to the
        button's callbacks; for a button that gives a verdict, the acknowledgement that
        finishes the browser's notice is held for :meth:`settle` (which may come at once)."""
        with self._lock:
            hold = last and t.component in self._verdicts
            if last:
                self._live.pop((t.client_id, t.uuid), None)
            if hold:
                self._settling[(t.client_id, t.component)] = t
        if not hold:
            inner()
            return
        with t.gui.holding_acks(t.uuid, t.held):
            inner()

    def _check_idle(self, client_id: int, uuid: str, idle: float) -> None:
        with self._lock:
            t = self._live.get((client_id, uuid))
        if t is None:
            return
        quiet = time.monotonic() - t.last
        if quiet < idle:
            asyncio.get_running_loop().call_later(idle - quiet, self._check_idle, client_id,
                                                  uuid, idle)
            return
        self._drop(t, f"no part for {idle:g} s ({UPLOAD_IDLE}); dropped after "
                      f"{t.received:,} of {t.declared:,} bytes")

    # --- refusing -----------------------------------------------------------------------------

    def _drop(self, t: _Transfer, reason: str | None) -> None:
        """Forget a transfer that had started, its parts freed; ``reason``: tell the tab."""
        with self._lock:
            self._live.pop((t.client_id, t.uuid), None)
        t.gui.drop_transfer(t.uuid)
        release_freed_memory()
        if reason is not None:
            self._refuse(t, reason)

    def _refuse(self, t: _Transfer, reason: str) -> None:
        self.dropped += 1
        log.info("upload %r refused: %s", t.filename[:80], reason)
        t.gui.end_upload(t.client_id, t.component, t.uuid, None)
        try:
            self._refused(t.client_id, t.filename, reason)
        except Exception:
            log.debug("refusal not shown", exc_info=True)
