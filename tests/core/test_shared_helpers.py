"""The one place of each small job: angles and wind components, 1 Hz interpolation, thinning,
drop counts (hand-worked cases and properties)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from core.errors import count_dropped
from core.thinning import every_kth
from core.timegrid import interpolate_gapped, interpolate_reports, whole_seconds
from core.vectors import (
    angle_diff_deg,
    components,
    course_deg,
    speed_direction_from_uv,
    uv_from_speed_direction,
    wrap_deg,
)


def test_angles_by_hand() -> None:
    np.testing.assert_allclose(wrap_deg([190.0, -190.0, 180.0, 0.0]), [-170, 170, -180, 0])
    np.testing.assert_allclose(angle_diff_deg([350.0, 10.0], [10.0, 350.0]), [20.0, 20.0])
    assert course_deg(1.0, 0.0) == 90.0 and course_deg(0.0, -1.0) == 180.0
    assert course_deg(-1.0, 0.0) == 270.0


def test_wind_from_the_west_blows_east() -> None:
    u, v = uv_from_speed_direction(np.array([10.0]), np.array([270.0]))
    np.testing.assert_allclose([u[0], v[0]], [10.0, 0.0], atol=1e-12)
    e, n = components(np.array([10.0]), np.array([90.0]))  # a course TO the east
    np.testing.assert_allclose([e[0], n[0]], [10.0, 0.0], atol=1e-12)


@given(st.floats(0.1, 80.0), st.floats(0.0, 359.9))
def test_wind_components_round_trip(speed: float, direction: float) -> None:
    s, d = speed_direction_from_uv(*uv_from_speed_direction(np.array([speed]),
                                                           np.array([direction])))
    assert s[0] == pytest.approx(speed, rel=1e-12)
    assert angle_diff_deg(d[0], direction) < 1e-9


def test_interpolation_to_whole_seconds_by_hand() -> None:
    grid = whole_seconds(0.5, 10.2)
    np.testing.assert_array_equal(grid, np.arange(1.0, 11.0))
    t = np.array([0.5, 2.5, 9.5])  # 2.5 → 9.5 is a 7 s gap
    v = np.array([0.0, 2.0, 9.0])
    out = interpolate_gapped(t, v, grid, max_gap_s=5.0)
    np.testing.assert_allclose(out[:2], [0.5, 1.5])  # 1 s and 2 s: between 0.5 and 2.5
    assert np.isnan(out[2:]).all()  # across the long gap, and after the last report
    assert interpolate_gapped(t, v, grid, max_gap_s=7.0)[2] == pytest.approx(2.5)


def test_raw_columns_lose_missing_values_and_keep_the_first_of_a_time() -> None:
    t = np.array([0.0, 1.0, 1.0, np.nan, 3.0])
    v = np.array([0.0, 10.0, 99.0, 5.0, np.nan])
    out = interpolate_reports(t, v, np.array([0.0, 1.0, 2.0]), max_gap_s=3.0)
    np.testing.assert_allclose(out[:2], [0.0, 10.0])
    assert np.isnan(out[2])  # 3.0 has no value: nothing after 1.0


@given(st.integers(0, 5000), st.integers(1, 700))
def test_every_kth_keeps_at_most_that_many(n: int, most: int) -> None:
    idx = every_kth(n, most)
    assert len(idx) <= most and (n == 0 or idx[0] == 0)
    assert len(idx) == min(n, len(idx)) and np.all(np.diff(idx) == (idx[1] - idx[0]
                                                                    if len(idx) > 1 else 0))
    assert n == 0 or len(idx) > most // 2 or len(idx) == n  # not thinned more than needed


def test_drop_counts_add_up_by_reason() -> None:
    counts: dict[str, int] = {}
    count_dropped(counts, "bad", 2)
    count_dropped(counts, "bad", 3)
    count_dropped(counts, "none", 0)
    assert counts == {"bad": 5}
