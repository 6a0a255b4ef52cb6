"""The benchmarks' one timer: the best of a few calls (the least disturbed by other work)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def best_of(fn: Callable[[], T], repeats: int = 3) -> tuple[float, T]:
    """(the shortest of ``repeats`` wall times of ``fn()`` in seconds, the last result)."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats}")
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return min(times), result


def best_time_s(fn: Callable[[], object], repeats: int = 3) -> float:
    """The shortest of ``repeats`` wall times of ``fn()``, in seconds."""
    return best_of(fn, repeats)[0]
