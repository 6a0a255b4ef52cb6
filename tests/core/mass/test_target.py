"""pick_target's one-pass segment rule against the rule applied aircraft by aircraft."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from benchmarks.traffic import write_traffic
from core.flight import Flight, load_flight
from core.mass.segment import MIN_LENGTH_S, longest_run, per_second, usable_seconds
from core.mass.simulate import simulate_climb
from core.mass.target import climb_lengths, pick_target
from tests.conftest import SAMPLES


def lengths_one_by_one(flight: Flight, aircraft: list[str] | None = None) -> dict[str, int]:
    """The reference: segment.py's per-aircraft table and rule, as climb_segment uses them."""
    out = {}
    for icao in flight.aircraft if aircraft is None else aircraft:
        start, stop = longest_run(usable_seconds(per_second(flight, icao)[0]))
        out[icao] = stop - start if stop - start >= MIN_LENGTH_S else 0
    return out


@pytest.mark.parametrize("name", ["sample.csv", "climb_AFR34ZG_LFPG.csv",
                                  "climb_BAW3AK_LFBO.csv", "climb_fuelflow_a320.csv"])
def test_equal_to_the_rule_per_aircraft_on_the_samples(name: str) -> None:
    flight = load_flight(SAMPLES / name)
    expected = lengths_one_by_one(flight)
    assert climb_lengths(flight) == expected
    assert max(expected.values()) >= MIN_LENGTH_S  # the samples hold a climb to find


def test_equal_on_the_schiphol_hour(schiphol_flight) -> None:
    got = climb_lengths(schiphol_flight)
    climbs = [k for k, v in got.items() if v > 0]
    some = sorted(set(schiphol_flight.aircraft[::4]) | set(climbs))  # ~80 of its 296 aircraft
    assert len(got) == 296 and climbs == ["4851b3"]
    assert {k: got[k] for k in some} == lengths_one_by_one(schiphol_flight, some)


def test_equal_on_rough_generated_traffic(tmp_path) -> None:
    """Gaps, repeated and fractional times, no vertical rate, tracks across ±180°, lone reports."""
    flight = load_flight(write_traffic(tmp_path / "traffic.csv", hours=1, per_hour=28, rough=True))
    expected = lengths_one_by_one(flight)
    got = climb_lengths(flight)
    assert got == expected
    assert list(got) == flight.aircraft
    lengths = np.array(list(expected.values()))
    assert (lengths >= MIN_LENGTH_S).sum() >= 5 and (lengths == 0).sum() >= 5
    assert pick_target(flight) == max(expected, key=expected.__getitem__)


def _climb(icao: str, t0: float, seed: int, **kw: object) -> pd.DataFrame:
    frame = simulate_climb("B737", 60000.0, 0.96, noise="n2", seed=seed, **kw)
    frame["icao24"] = icao
    frame["timestamp"] += t0 - frame["timestamp"].iloc[0]
    return frame


def test_ties_go_to_the_first_aircraft_and_no_climb_gives_none(tmp_path) -> None:
    twin = _climb("aaaaaa", 1.7e9, 0, duration_s=100)
    frame = pd.concat([_climb("bbbbbb", 1.7e9 - 500, 1, climb_rate_fpm=0.0, duration_s=90),
                       twin, twin.assign(icao24="cccccc")], ignore_index=True)
    path = tmp_path / "twins.csv"
    frame.to_csv(path, index=False)
    flight = load_flight(path)
    lengths = climb_lengths(flight)
    assert lengths == lengths_one_by_one(flight)  # climbs straight to their ends, end to end
    assert lengths["bbbbbb"] == 0 and lengths["aaaaaa"] == lengths["cccccc"] > 0
    assert pick_target(flight) == "aaaaaa"
    level = tmp_path / "level.csv"
    frame[frame["icao24"] == "bbbbbb"].to_csv(level, index=False)
    assert pick_target(load_flight(level)) is None


def test_vertical_rate_from_the_altitude_where_none_is_reported(tmp_path) -> None:
    frame = _climb("dddddd", 1.7e9, 2, duration_s=100)
    frame["vertical_rate"] = np.nan
    path = tmp_path / "novr.csv"
    frame.to_csv(path, index=False)
    flight = load_flight(path)
    assert climb_lengths(flight) == lengths_one_by_one(flight)
    assert climb_lengths(flight)["dddddd"] >= MIN_LENGTH_S
