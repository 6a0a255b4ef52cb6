"""Helpers of the shared parts' tests."""

from __future__ import annotations

import threading
from collections.abc import Callable


def ask_at_once(ask: Callable[[Callable[[], object]], object], n: int = 8
                ) -> tuple[int, list[object]]:
    """``n`` threads call ``ask(compute)`` together while the first computation is held up:
    (how many computations ran, what each thread got)."""
    calls, gate, out = [], threading.Event(), []

    def compute() -> object:
        calls.append(1)
        gate.wait(2)
        return object()

    threads = [threading.Thread(target=lambda: out.append(ask(compute))) for _ in range(n)]
    for t in threads:
        t.start()
    gate.set()
    for t in threads:
        t.join()
    return len(calls), out
