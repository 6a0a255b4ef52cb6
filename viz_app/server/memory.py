"""Giving memory back after a tab closes.

A session's arrays are freed when its tab closes, but glibc keeps freed pages in the malloc
arena of the thread that used them, and viser's worker threads each get an arena of their own:
measured, the server's resident memory climbed from 146 MB to 1.6 GB over five cycles of six
tabs although every session was freed. The server therefore caps the arenas before its threads
start (``mallopt(M_ARENA_MAX)``, the setting ``MALLOC_ARENA_MAX`` would give) and trims the
heap (``malloc_trim``) once a tab has gone. Without glibc (musl, macOS) both do nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import threading

M_ARENA_MAX = -8  # glibc's mallopt parameter number
ARENAS = 2
_libc: ctypes.CDLL | None = None
_timer: threading.Timer | None = None
_timer_lock = threading.Lock()


def _glibc() -> ctypes.CDLL | None:
    global _libc
    if _libc is None:
        try:
            lib = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
            lib.malloc_trim, lib.mallopt  # noqa: B018  (glibc only)
        except (OSError, AttributeError):
            return None
        _libc = lib
    return _libc


def limit_arenas(n: int = ARENAS) -> bool:
    """Cap glibc's malloc arenas (call before threads start); whether it took effect."""
    lib = _glibc()
    return bool(lib is not None and lib.mallopt(M_ARENA_MAX, n) == 1)


def trim_now() -> None:
    """Collect cycles, then return the free heap pages to the system."""
    gc.collect()
    lib = _glibc()
    if lib is not None:
        lib.malloc_trim(0)


def release_freed_memory(delay_s: float = 1.0) -> None:
    """:func:`trim_now` after ``delay_s`` (a closing session's threads finish meanwhile);
    calls within the delay are folded into one."""
    global _timer
    with _timer_lock:
        if _timer is not None and _timer.is_alive():
            return
        _timer = threading.Timer(delay_s, trim_now)
        _timer.daemon = True
        _timer.start()
