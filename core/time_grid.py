"""Per-second tables without per-second memory over empty time."""

from __future__ import annotations

import numpy as np

EMPTY_GAP_S = 600.0  # a longer time without reports is not laid out second by second


def seconds_grid(t: np.ndarray, max_empty_s: float = EMPTY_GAP_S) -> np.ndarray:
    """Whole seconds from the first to the last report, except inside gaps between reports
    longer than ``max_empty_s``: such a gap keeps one second (a row without data, so that no
    run of seconds crosses it) instead of one per second (a stray report decades away would
    otherwise lay out 10⁹ rows)."""
    t = np.unique(t[np.isfinite(t)])
    if t.size == 0:
        return np.zeros(0)
    cut = np.flatnonzero(np.diff(t) > max_empty_s)
    starts, stops = np.ceil(t[np.r_[0, cut + 1]]), np.floor(t[np.r_[cut, t.size - 1]])
    parts = []
    for k, (a, b) in enumerate(zip(starts, stops, strict=True)):
        parts.append(np.arange(a, b + 1.0))
        if k < len(cut):
            parts.append(np.array([b + 1.0]))
    return np.concatenate(parts)
