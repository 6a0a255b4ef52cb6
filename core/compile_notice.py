"""Hear when numba compiles, so that a long first run can say why it is long.

The filters' kernels are compiled by numba on their first call on a machine (about half a
minute of the first ``viz-app estimate`` after an install, on 2 cores) and loaded from its disk
cache afterwards (about a second). Nothing shows progress during a compile, so the command and
the app say so in words instead: a :class:`CompileWatch` hears numba's ``numba:compile`` events
(fired on a compile, not on a load from the cache; numba's event API), in every thread, and
calls ``on_first`` at the first compile and ``on_busy(True/False)`` as each begins and ends.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

log = logging.getLogger(__name__)
FIRST_RUN = ("compiling the filters for this machine: the first run after an install takes "
             "about half a minute; later runs load them from the cache")


@dataclass
class CompileWatch:
    """What was compiled while it listened: compiles (top-level ones), seconds spent, and
    whether one is going on now."""

    on_first: Callable[[], None] | None = None
    on_busy: Callable[[bool], None] | None = None
    compiles: int = 0
    seconds: float = 0.0
    _depth: int = 0
    _since: float = 0.0
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def compiling(self) -> bool:
        return self._depth > 0

    def start(self) -> None:
        with self._lock:
            self._depth += 1
            if self._depth > 1:  # a compile inside another (a called njit function)
                return
            self._since = time.perf_counter()
            self.compiles += 1
            first = self.compiles == 1
        if first and self.on_first is not None:
            _quietly(self.on_first)
        if self.on_busy is not None:
            _quietly(self.on_busy, True)

    def end(self) -> None:
        with self._lock:
            self._depth = max(self._depth - 1, 0)
            if self._depth > 0:
                return
            self.seconds += time.perf_counter() - self._since
        if self.on_busy is not None:
            _quietly(self.on_busy, False)


def _quietly(call: Callable[..., None], *args: object) -> None:
    """``call(*args)``; what it raises is logged, not passed on: it runs inside numba's
    compile, which an error of a notice must not break."""
    try:
        call(*args)
    except Exception:
        log.exception("a compile notice failed")


def listen_for_compiles(watch: CompileWatch) -> Callable[[], None]:
    """Let ``watch`` hear every numba compile in the process from now on; returns the call
    that stops it (nothing to hear without numba)."""
    try:
        from numba.core import event
    except ImportError:  # no numba: nothing compiles
        return lambda: None

    class _Listener(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            watch.start()

        def on_end(self, ev: event.Event) -> None:
            watch.end()

    listener = _Listener()
    event.register("numba:compile", listener)  # type: ignore[no-untyped-call]
    return lambda: event.unregister("numba:compile", listener)  # type: ignore[no-untyped-call]


@contextmanager
def watching_compiles(on_first: Callable[[], None] | None = None) -> Iterator[CompileWatch]:
    """A :class:`CompileWatch` that hears every numba compile while the block runs."""
    watch = CompileWatch(on_first)
    stop = listen_for_compiles(watch)
    try:
        yield watch
    finally:
        stop()
