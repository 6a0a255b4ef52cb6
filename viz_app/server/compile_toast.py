"""While numba compiles the filters (the first run after an install: about half a minute, in
which the Mass tab stays at its first step and no plot moves), every tab shows a notification
that says so, and the terminal a line (``core.compile_notice``)."""

from __future__ import annotations

import threading
from typing import Any

import viser

from core import FIRST_RUN, CompileWatch, listen_for_compiles

TITLE = "Compiling the filters for this machine"
BODY = ("The first run after an install takes about half a minute; the plots move on when it is "
        "done. Later runs load the compiled filters from the cache.")
QUIET_S = 1.5  # the filters compile function by function: the note stays over the gaps


class CompileToast:
    """Listens for the server's life (:meth:`close` stops it); ``joined``/``left`` as tabs
    come and go."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        self._shown: dict[int, Any] = {}  # client id: its notification's handle
        self._lock = threading.Lock()
        self._timer: threading.Timer | None = None
        self.watch = CompileWatch(on_first=self._say_on_terminal, on_busy=self._busy)
        self._stop = listen_for_compiles(self.watch)

    @staticmethod
    def _say_on_terminal() -> None:
        print(f"viz-app: {FIRST_RUN} …", flush=True)

    def _busy(self, busy: bool) -> None:
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
                self._timer = None
            if busy:
                for client in self.server.get_clients().values():
                    self._show(client)
            else:
                self._timer = threading.Timer(QUIET_S, self._hide_if_quiet)
                self._timer.daemon = True
                self._timer.start()

    def _show(self, client: viser.ClientHandle) -> None:
        if client.client_id in self._shown:
            return
        try:
            self._shown[client.client_id] = client.add_notification(
                TITLE, BODY, loading=True, with_close_button=True)
        except Exception:  # a tab that is leaving: it needs no note
            pass

    def _hide_if_quiet(self) -> None:
        with self._lock:
            if self.watch.compiling:
                return
            shown, self._shown = self._shown, {}
        for handle in shown.values():
            try:
                handle.remove()
            except Exception:  # its tab left meanwhile
                pass

    @property
    def showing(self) -> frozenset[int]:
        """The tabs (client ids) that show the note now."""
        with self._lock:
            return frozenset(self._shown)

    def joined(self, client: viser.ClientHandle) -> None:
        """A new tab: the note too, if a compile is going on."""
        with self._lock:
            if self.watch.compiling:
                self._show(client)

    def left(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._shown.pop(client.client_id, None)

    def close(self) -> None:
        self._stop()
        with self._lock:
            if self._timer is not None:
                self._timer.cancel()
