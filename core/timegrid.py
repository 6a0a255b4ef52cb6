"""Reports at irregular times to a 1 Hz grid: the one linear interpolator of the project.

A value at second t is interpolated between the reports just before and just after t (the
report itself when one falls on t), and only when those two are at most ``max_gap_s`` apart:
across a longer gap the value is unknown (NaN), never invented.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def whole_seconds(t_first: float, t_last: float) -> NDArray[np.float64]:
    """The integer seconds within [t_first, t_last] (see :func:`seconds_grid` for reports that
    may be far apart)."""
    return np.arange(np.ceil(t_first), np.floor(t_last) + 1.0)


EMPTY_GAP_S = 600.0  # a longer time without reports is not laid out second by second


def seconds_grid(t: NDArray[np.float64], max_empty_s: float = EMPTY_GAP_S
                 ) -> NDArray[np.float64]:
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


def interpolate_gapped(times: NDArray[np.float64], values: NDArray[np.float64],
                       grid: NDArray[np.float64], max_gap_s: float) -> NDArray[np.float64]:
    """Linear interpolation at ``grid`` between bracketing reports at most ``max_gap_s`` apart.

    ``times`` sorted, ``values`` finite (see :func:`interpolate_reports` for raw columns); where
    several reports share a time, the last is taken.
    """
    out = np.full(grid.shape, np.nan)
    if times.size == 0:
        return out
    after = np.searchsorted(times, grid, side="left")  # first report >= t
    before = np.searchsorted(times, grid, side="right") - 1  # last report <= t
    ok = (before >= 0) & (after < times.size)
    b, a = before[ok], after[ok]
    gap = times[a] - times[b]
    close = gap <= max_gap_s
    w = np.where(gap > 0, (grid[ok] - times[b]) / np.where(gap > 0, gap, 1.0), 0.0)
    value = values[b] + w * (values[a] - values[b])
    out[np.flatnonzero(ok)[close]] = value[close]
    return out


def interpolate_reports(times: NDArray[np.float64], values: NDArray[np.float64],
                        grid: NDArray[np.float64], max_gap_s: float) -> NDArray[np.float64]:
    """:func:`interpolate_gapped` of a raw column: reports with a missing time or value are
    left out, and of reports at the same time the first is taken."""
    ok = np.isfinite(times) & np.isfinite(values)
    t, first = np.unique(times[ok], return_index=True)
    return interpolate_gapped(t, values[ok][first], grid, max_gap_s)
