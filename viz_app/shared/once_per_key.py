"""Compute a value once per key, however many threads ask for it at the same time.

:class:`OncePerKey` is the double-checked pattern that the flight library and the run cache
share: look the key up under the owner's lock; on a miss wait on the key's own lock (so other
keys are not held up), look again (another thread may have computed it meanwhile), compute
outside the owner's lock, and store under it. The owner keeps its own container and eviction:
``lookup`` and ``store`` run under the owner's lock. An error in ``compute`` propagates and
nothing is stored, so the next ask computes again; the key's lock is dropped either way, so
failed keys do not pile up. :class:`LruOnce` adds a bounded store, least recently used first.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")


class OncePerKey(Generic[V]):
    """Per-key locks around ``lookup → compute → store`` under an owner's lock."""

    def __init__(self, lock: threading.Lock) -> None:
        self._lock = lock
        self._key_locks: dict[Hashable, threading.Lock] = {}

    def get(self, key: Hashable, lookup: Callable[[], V | None], compute: Callable[[], V],
            store: Callable[[V], None]) -> V:
        """The value of ``key``: ``lookup()`` if it has one, else ``compute()`` (once), stored."""
        with self._lock:
            hit = lookup()
            if hit is not None:
                return hit
            key_lock = self._key_locks.setdefault(key, threading.Lock())
        with key_lock:
            with self._lock:
                hit = lookup()
            if hit is not None:
                return hit
            try:
                value = compute()
                with self._lock:
                    store(value)
            finally:
                with self._lock:
                    if self._key_locks.get(key) is key_lock:
                        del self._key_locks[key]
            return value

    @property
    def pending(self) -> int:
        """Keys with a lock now (being computed, or waited for)."""
        with self._lock:
            return len(self._key_locks)


class LruOnce(Generic[V]):
    """At most ``size`` values, each computed once per key (:class:`OncePerKey`); the least
    recently used goes first. ``computed`` counts the computations (tests, benchmarks)."""

    def __init__(self, lock: threading.Lock, size: int) -> None:
        self.size = size
        self.computed = 0
        self._values: OrderedDict[Hashable, V] = OrderedDict()
        self._once: OncePerKey[V] = OncePerKey(lock)

    def get(self, key: Hashable, compute: Callable[[], V]) -> V:
        def lookup() -> V | None:
            hit = self._values.get(key)
            if hit is not None:
                self._values.move_to_end(key)
            return hit

        def store(value: V) -> None:
            self.computed += 1
            self._values[key] = value
            while len(self._values) > self.size:
                self._values.popitem(last=False)

        return self._once.get(key, lookup, compute, store)
