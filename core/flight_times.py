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

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from core.errors import count_dropped
from core.limits import UNIX_S_MAX

# rows set aside by set_aside_far_times, under this reason (Flight.dropped)
FAR_IN_TIME = "far in time from the rest of the file"
SHARE = 0.99
MARGIN_S = 3600.0


@dataclass(frozen=True)
class KeptTimes:
    """The groups of reports kept by the rule of the module docstring: their spans (first,
    last time, in order) and the first and last kept time."""

    spans: NDArray[np.float64]  # (groups, 2)
    first: float
    last: float

    def holds(self, t: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each time lies in a kept group."""
        i = np.searchsorted(self.spans[:, 0], t, side="right") - 1
        ok = i >= 0
        ok[ok] = t[ok] <= self.spans[i[ok], 1]
        return ok


def kept_times(s: NDArray[np.float64], counts: NDArray[np.int64], share: float = SHARE,
               margin_s: float = MARGIN_S) -> KeptTimes:
    """The rule on distinct times ``s`` (sorted) with how many rows have each: the same answer
    as on the rows themselves, so that parts of a file can send their counts, not their rows."""
    if s.size == 0:
        return KeptTimes(np.zeros((0, 2)), np.nan, np.nan)
    upto = np.cumsum(counts)
    before = upto - counts
    k = max(1, int(np.ceil(share * upto[-1])))
    starts = np.flatnonzero(before + k <= upto[-1])
    ends = np.searchsorted(upto, before[starts] + k, side="left")  # the k-th row from a start
    i = int(np.argmin(s[ends] - s[starts]))  # the first of the shortest spans
    lo, hi = s[starts[i]] - margin_s, s[ends[i]] + margin_s
    # groups of reports separated by more than margin_s; a group is set aside only whole
    cut = np.flatnonzero(np.diff(s) > margin_s)
    first = s[np.concatenate([[0], cut + 1])]
    last = s[np.concatenate([cut, [s.size - 1]])]
    inside = ~((last < lo) | (first > hi))
    spans = np.column_stack([first[inside], last[inside]])
    return KeptTimes(spans, float(spans[0, 0]), float(spans[-1, 1]))


def far_from_rest(t: NDArray[np.float64], share: float = SHARE, margin_s: float = MARGIN_S
                  ) -> tuple[NDArray[np.bool_], float, float]:
    """Which of the finite times ``t`` to set aside, and the kept span (first, last time).

    ``t`` in any order; the answer is in the same order. O(n log n) time, O(n) memory.
    """
    if t.size == 0:
        return np.zeros(0, dtype=bool), np.nan, np.nan
    s, inverse, counts = np.unique(t, return_inverse=True, return_counts=True)
    kept = kept_times(s, counts, share, margin_s)
    return ~kept.holds(s)[inverse], kept.first, kept.last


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
                         dropped: dict[str, int], notes: list[str] | None,
                         kept: KeptTimes | None = None, part: str = "") -> list[str]:
    """Rows far in time from the rest set aside and counted; the first three named (``part``
    before their line: a part of a file). ``kept``: the groups of the whole file, when this
    table is a part of it; without it, of this table (:func:`far_from_rest`). The note naming
    them (:func:`far_note`) goes into ``notes`` unless that is None."""
    rows = np.flatnonzero(keep.to_numpy())
    t = table["timestamp"].to_numpy(dtype=float)[rows]
    if kept is None:
        kept = kept_times(*np.unique(t, return_counts=True))
    aside = ~kept.holds(t)
    n = int(aside.sum())
    if n == 0:
        return []
    count_dropped(dropped, FAR_IN_TIME, n)
    keep.iloc[rows[aside]] = False
    line = lines.to_numpy()
    named = [(f"{part}line {int(line[r])} at " if line[r] else "") + _utc(tr)
             for r, tr in zip(rows[aside][:3], t[aside][:3], strict=True)]
    if notes is not None:
        notes.append(far_note(named, n, kept))
    return named


def far_note(named: list[str], n: int, kept: KeptTimes) -> str:
    """The note on ``n`` rows set aside, the first three of them ``named``."""
    more = f" and {n - 3} more" if n > 3 else ""
    end = _utc(kept.last)
    if end[:10] == _utc(kept.first)[:10]:
        end = end[11:]
    return f"far in time: {', '.join(named[:3])}{more} (the rest lies within " \
           f"{_utc(kept.first)} - {end})"


def _utc(t: float) -> str:
    return pd.Timestamp(t, unit="s", tz="UTC").strftime("%Y-%m-%d %H:%M:%S UTC")
