"""Time gaps are data, not a grid: a stray timestamp, a file in two far-apart halves or one
aircraft's track split by years costs memory by its rows, never by the seconds between them.

Each case runs the stages that lay out seconds (the target search, the mass segment table and
the wind filter) on the bundled sample changed as a decoder or an export would change it, and
compares the peak of traced allocations with the unchanged file's.
"""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable

import numpy as np
import pandas as pd
import pytest

from core.flight import load_flight
from core.flight_times import FAR_IN_TIME, far_from_rest
from core.mass.segment import per_second
from core.mass.target import climb_lengths
from core.wind.estimate import estimate_wind
from tests.conftest import SAMPLES

DAY = 86_400.0
YEAR = 365 * DAY


@pytest.fixture(scope="module")
def sample() -> pd.DataFrame:
    return pd.read_csv(SAMPLES / "sample.csv")


@pytest.fixture(scope="module")
def base_peak(sample, tmp_path_factory) -> int:
    path = tmp_path_factory.mktemp("base") / "base.csv"
    sample.to_csv(path, index=False)
    return _peak(_stages(path)[1])


def _peak(fn: Callable[[], object]) -> int:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _stages(path):
    flight = load_flight(path)

    def run() -> None:
        lengths = climb_lengths(flight)
        per_second(flight, flight.aircraft[0])  # the aircraft whose track is split
        estimate_wind(flight)
        assert lengths

    return flight, run


def test_far_from_rest_sets_aside_a_stray_group_only():
    rng = np.random.default_rng(0)
    hour = 1_717_243_200.0 + np.sort(rng.uniform(0, 3600, 4000))
    early = np.r_[3.0, hour]
    aside, first, last = far_from_rest(early)
    assert aside.tolist() == [True] + [False] * 4000
    assert (first, last) == (hour[0], hour[-1])
    late = np.r_[hour, 4_102_444_000.0]
    assert far_from_rest(late)[0].sum() == 1
    # ten days without a gap keep every row: its ends are not cut off from the rest
    days = 1_717_243_200.0 + np.arange(0, 10 * DAY, 60.0)
    assert not far_from_rest(days)[0].any()
    # two halves years apart keep both: each holds half the rows
    halves = np.r_[hour, hour + 5 * YEAR]
    assert not far_from_rest(halves)[0].any()
    # a stray group of 1 % set aside whole; answers in the input's order
    t = np.r_[hour[:2000], hour[:20] - 2 * DAY, hour[2000:]]
    shuffled = rng.permutation(t.size)
    aside = far_from_rest(t[shuffled])[0]
    assert aside.sum() == 20
    assert (t[shuffled][aside] < hour[0] - DAY).all()


def test_a_stray_timestamp_is_set_aside_and_named(tmp_path, sample):
    df = sample.copy()
    df.loc[2064, "timestamp"] = 3  # 1970-01-01 00:00:03, line 2066 of the file
    path = tmp_path / "stray.csv"
    df.to_csv(path, index=False)
    flight = load_flight(path)
    assert len(flight.frame) == len(df) - 1
    assert flight.dropped == {FAR_IN_TIME: 1}
    text = flight.report()
    assert "line 2066 at 1970-01-01 00:00:03 UTC" in text
    assert "the rest lies within 2024-06-01" in text


@pytest.mark.parametrize("case", ["stray early", "halves 5 years apart",
                                  "one track 3 years apart"])
def test_memory_grows_with_the_rows_not_with_the_span(tmp_path, sample, base_peak, case):
    df = sample.copy()
    if case == "stray early":
        df.loc[len(df) // 2, "timestamp"] = 3
    elif case == "halves 5 years apart":
        df.loc[df.index >= len(df) // 2, "timestamp"] += 5 * YEAR
    else:
        first = df["icao24"].iloc[0]
        rows = df.index[df["icao24"] == first]
        df.loc[rows[len(rows) // 2:], "timestamp"] += 3 * YEAR
    path = tmp_path / "changed.csv"
    df.to_csv(path, index=False)
    flight, run = _stages(path)
    span = flight.frame["timestamp"].max() - flight.frame["timestamp"].min()
    assert span < DAY if case == "stray early" else span > 2 * YEAR
    base, peak = base_peak, _peak(run)
    # the same rows: the same memory, to allocator noise (one laid-out second per aircraft
    # and gap; a day of seconds for one aircraft alone would be 20 times the sample's)
    assert peak < 1.3 * base + (1 << 20), (case, peak, base)


def test_the_target_search_skips_a_gap_of_a_day_second_by_second(tmp_path, sample):
    # one aircraft's track split by a day: before, 86,400 seconds were laid out for it
    df = sample.copy()
    first = df["icao24"].iloc[0]
    rows = df.index[df["icao24"] == first]
    df.loc[rows[len(rows) // 2:], "timestamp"] += DAY
    path = tmp_path / "split.csv"
    df.to_csv(path, index=False)
    flight = load_flight(path)
    sample_path = tmp_path / "sample.csv"
    sample.to_csv(sample_path, index=False)
    same = load_flight(sample_path)
    split_peak = _peak(lambda: climb_lengths(flight))
    peak = _peak(lambda: climb_lengths(same))
    assert split_peak < 1.3 * peak + (256 << 10)
    # and the answer for every other aircraft is the unchanged file's
    a, b = climb_lengths(flight), climb_lengths(same)
    assert {k: v for k, v in a.items() if k != first} == {
        k: v for k, v in b.items() if k != first}
