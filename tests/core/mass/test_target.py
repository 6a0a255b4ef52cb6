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


def _retyped(tmp_path, types: dict[str, str]):
    frame = pd.read_csv(SAMPLES / "sample.csv")
    for icao, code in types.items():
        frame.loc[frame["icao24"] == icao, "typecode"] = code
    path = tmp_path / "retyped.csv"
    frame.to_csv(path, index=False)
    return load_flight(path)


def test_the_longest_climb_of_a_type_the_mass_filter_models_is_taken(tmp_path) -> None:
    flight = load_flight(SAMPLES / "sample.csv")
    lengths = climb_lengths(flight)
    order = sorted((a for a in lengths if lengths[a] > 0), key=lambda a: -lengths[a])
    assert pick_target(flight) == order[0]
    # the longest as a type openap does not list, the next as one it lists without a drag
    # polar (B739): the third longest is taken
    retyped = _retyped(tmp_path, {order[0]: "C172", order[1]: "B739"})
    assert pick_target(retyped) == order[2]
    # no type modelled: the longest climb still, for the user to give its type
    everyone = _retyped(tmp_path, dict.fromkeys(order, "C172"))
    assert pick_target(everyone) == order[0]


def test_a_file_type_not_modelled_is_a_note_not_an_error(tmp_path) -> None:
    from core.errors import ParameterError
    from core.mass.estimate import prepare_mass_run
    from core.mass.segment import NotApplicable

    flight = load_flight(SAMPLES / "sample.csv")
    target = pick_target(flight)
    retyped = _retyped(tmp_path, {target: "C172"})
    with pytest.raises(NotApplicable, match=f"type of {target}, C172, is not one the mass"):
        prepare_mass_run(retyped, target=target)
    with pytest.raises(ParameterError, match="unknown aircraft type 'C172'"):
        prepare_mass_run(flight, target=target, aircraft="C172")


@pytest.mark.parametrize("dropped", [["groundspeed"], ["groundspeed", "track"]])
def test_no_climb_names_a_missing_ground_velocity(tmp_path, dropped) -> None:
    from core.mass.estimate import prepare_mass_run
    from core.mass.segment import NotApplicable

    path = tmp_path / "no_velocity.csv"
    pd.read_csv(SAMPLES / "sample.csv").drop(columns=dropped).to_csv(path, index=False)
    with pytest.raises(NotApplicable, match=f"the file has no {' or '.join(dropped)} "):
        prepare_mass_run(load_flight(path))
