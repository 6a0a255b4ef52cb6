"""The timestamps of a flight file: parsed (numbers or ISO 8601), their unit detected, and the
rows far in time from the rest set aside (a decoder's placeholder time, a stray clock).

A row is set aside when it lies in a group of reports that is cut off from the others by more
than ``MARGIN_S`` without reports, and that whole group lies outside the shortest span holding
``SHARE`` of the file's rows, widened by ``MARGIN_S`` on each side. One row at 1970-01-01
00:00:03 among rows of 2024 is set aside; a file of ten days without gaps keeps every row (its
ends are not cut off); a file whose two halves are years apart keeps both (each half is in the
span of 99 % of its rows), and the per-second work then skips the empty years
(:func:`core.timegrid.seconds_grid`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from core.errors import count_dropped
from core.limits import UNIX_S_MAX

# rows set aside by set_aside_far_times, under this reason (Flight.dropped)
FAR_IN_TIME = "far in time from the rest of the file"
SHARE = 0.99
MARGIN_S = 3600.0


def far_from_rest(t: NDArray[np.float64], share: float = SHARE, margin_s: float = MARGIN_S
                  ) -> tuple[NDArray[np.bool_], float, float]:
    """Which of the finite times ``t`` to set aside, and the kept span (first, last time).

    ``t`` in any order; the answer is in the same order. O(n log n) time, O(n) memory.
    """
    n = t.size
    if n == 0:
        return np.zeros(0, dtype=bool), np.nan, np.nan
    order = np.argsort(t, kind="stable")
    s = t[order]
    k = max(1, int(np.ceil(share * n)))
    widths = s[k - 1:] - s[: n - k + 1]
    i = int(np.argmin(widths))
    lo, hi = s[i] - margin_s, s[i + k - 1] + margin_s
    # groups of reports separated by more than margin_s; a group is set aside only whole
    group = np.concatenate([[0], np.cumsum(np.diff(s) > margin_s)])
    first = np.full(group[-1] + 1, np.inf)
    last = np.full(group[-1] + 1, -np.inf)
    np.minimum.at(first, group, s)
    np.maximum.at(last, group, s)
    outside = (last < lo) | (first > hi)
    aside = np.empty(n, dtype=bool)
    aside[order] = outside[group]
    kept = s[~outside[group]]
    return aside, float(kept[0]), float(kept[-1])


def parse_time(values: pd.Series) -> pd.Series:
    """Unix seconds from numbers or ISO 8601 strings; NaN where neither parses."""
    numeric = pd.to_numeric(values, errors="coerce")
    text = values.notna() & numeric.isna()
    if text.any():
        iso = pd.to_datetime(values[text].astype(str), utc=True, errors="coerce",
                             format="ISO8601")
        seconds = (iso - pd.Timestamp("1970-01-01", tz="UTC")).dt.total_seconds()
        numeric = numeric.astype(float)
        numeric[text] = seconds
    return numeric.astype(float)


def unix_seconds(t: pd.Series, notes: list[str]) -> pd.Series:
    """Unix seconds; a file whose median time is too large for seconds since 1970-2100 but
    fits as milliseconds, microseconds or nanoseconds is converted (and a note says so)."""
    finite = t[np.isfinite(t.to_numpy(dtype=float))]
    if finite.empty:
        return t
    median = float(finite.median())
    if median < UNIX_S_MAX:
        return t
    for unit, factor in (("milliseconds", 1e3), ("microseconds", 1e6), ("nanoseconds", 1e9)):
        if 0.0 <= median / factor < UNIX_S_MAX:
            notes.append(f"timestamps read as unix {unit}")
            return t / factor
    return t


def set_aside_far_times(table: pd.DataFrame, keep: pd.Series, lines: pd.Series,
                         dropped: dict[str, int], notes: list[str]) -> None:
    """Rows far in time from the rest (:func:`far_from_rest`) set aside, counted and named
    in a note (their lines and times, and the span the rest lies in)."""
    rows = np.flatnonzero(keep.to_numpy())
    t = table["timestamp"].to_numpy(dtype=float)[rows]
    aside, first, last = far_from_rest(t)
    n = int(aside.sum())
    if n == 0:
        return
    count_dropped(dropped, FAR_IN_TIME, n)
    keep.iloc[rows[aside]] = False
    line = lines.to_numpy()
    named = ", ".join((f"line {int(line[r])} at " if line[r] else "") + _utc(tr)
                      for r, tr in zip(rows[aside][:3], t[aside][:3], strict=True))
    more = f" and {n - 3} more" if n > 3 else ""
    end = _utc(last)
    if end[:10] == _utc(first)[:10]:
        end = end[11:]
    notes.append(f"far in time: {named}{more} (the rest lies within {_utc(first)} - {end})")


def _utc(t: float) -> str:
    return pd.Timestamp(t, unit="s", tz="UTC").strftime("%Y-%m-%d %H:%M:%S UTC")
