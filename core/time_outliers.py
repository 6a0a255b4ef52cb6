"""Rows far in time from the rest of a file: a decoder's placeholder time, a stray clock.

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
from numpy.typing import NDArray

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
