"""The take-off segment only on evidence of lift-off (core.mass.liftoff): climbs first seen in
the air fly the climb segment, tracks that leave the runway the take-off segment."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest

from core import load_flight
from core.mass import MassSettings, estimate_whole_climb, prepare_mass_run, simulate_climb
from core.mass.liftoff import airports_near, liftoff_evidence
from tests.conftest import SAMPLES
from viz_app.cli import main

SETTINGS = MassSettings(particles=1000)


def _flight(frame: pd.DataFrame, path: Path):
    frame.to_csv(path, index=False)
    return load_flight(path)


@pytest.mark.parametrize("typecode, mass, eta, alt_ft, tas_kt", [
    ("B737", 60000.0, 0.96, 2000.0, 200.0),
    ("A320", 66000.0, 0.97, 1500.0, 180.0),
    ("C550", 6000.0, 0.98, 3000.0, 160.0),
])
def test_a_climb_first_seen_in_the_air_is_not_a_takeoff(tmp_path: Path, typecode: str,
                                                       mass: float, eta: float, alt_ft: float,
                                                       tas_kt: float) -> None:
    """openap-physics climbs (speed held, the climb rate free, ISA+15) first seen 1,500–3,000 ft
    above Schiphol (the simulator's origin, elevation -11 ft)."""
    frame = simulate_climb(typecode, mass, eta, duration_s=130, start_alt_ft=alt_ft,
                           start_tas_kt=tas_kt, hold="speed", dT_k=15.0,
                           temperature_column=True, seed=2)
    run = prepare_mass_run(_flight(frame, tmp_path / "c.csv"), SETTINGS)
    assert run.segment_choice == "longest" and not run.params.takeoff_thrust
    assert "not a lift-off" in run.segment_reason and "EHAM" in run.segment_reason
    above = re.search(r"lowest report ([\d,]+) ft above the lowest airport", run.segment_reason)
    assert above and abs(float(above[1].replace(",", "")) - (alt_ft + 11)) < 100  # noisy alt


def test_a_simulated_takeoff_from_the_runway_is_one(tmp_path: Path) -> None:
    frame = simulate_climb("A320", 66000.0, 0.97, duration_s=60, start_alt_ft=0.0,
                           start_tas_kt=160.0, hold="speed", takeoff=True, flap_deg=10.0)
    run = prepare_mass_run(_flight(frame, tmp_path / "t.csv"), SETTINGS)
    assert run.segment_choice == "takeoff" and run.params.takeoff_thrust
    assert "EHAM" in run.segment_reason and run.segment_reason.endswith("lift-off")


@pytest.mark.parametrize("name, aircraft, says", [
    ("sample.csv", None, "above EHAM"),  # an airport at the lowest report's level
    ("climb_BAW3AK_LFBO.csv", "A320", "ground speed 5 kt"),  # seen taxiing
    ("climb_AFR34ZG_LFPG.csv", "A320", "317 ft above LFPG"),  # first seen 317 ft up
    ("climb_fuelflow_a320.csv", None, "no airport within 10 NM"),  # dead-reckoned positions
    ("climb_qar_a320.csv", None, "236 ft below LFOZ"),  # QNH: below the elevation
])
def test_the_bundled_takeoffs_show_their_lift_off(name: str, aircraft: str | None,
                                                  says: str) -> None:
    run = prepare_mass_run(load_flight(SAMPLES / name), SETTINGS, aircraft=aircraft)
    assert run.segment_choice == "takeoff", run.segment_reason
    assert says in run.segment_reason


@pytest.mark.parametrize("name, above_ft", [("climb_fuelflow_a320.csv", 2500.0),
                                             ("climb_qar_a320.csv", 2500.0)])
def test_recorded_takeoffs_cut_above_the_runway_fly_the_climb(tmp_path: Path, name: str,
                                                              above_ft: float) -> None:
    """The recorded A320s with their first report 2,500 ft above lift-off, as a file cut to an
    area or a receiver's coverage gives them."""
    frame = pd.read_csv(SAMPLES / name)
    frame = frame[frame["altitude"] >= frame["altitude"].iloc[0] + above_ft]
    run = prepare_mass_run(_flight(frame, tmp_path / name), SETTINGS)
    assert run.segment_choice == "longest" and "not a lift-off" in run.segment_reason


def test_an_onground_flag_is_evidence_where_nothing_else_is(tmp_path: Path) -> None:
    """Far from any airport and high up (no other evidence): the flag alone decides."""
    frame = simulate_climb("A320", 66000.0, 0.97, duration_s=60, start_alt_ft=4000.0,
                           start_tas_kt=160.0, hold="speed", origin=(-40.0, -120.0))
    assert airports_near(-40.0, -120.0).empty
    rep = load_flight(_flight(frame, tmp_path / "a.csv").path).track(frame["icao24"].iloc[0])
    assert not liftoff_evidence(rep).shown
    frame["onground"] = ["True"] * 3 + ["False"] * (len(frame) - 3)
    rep = _flight(frame, tmp_path / "b.csv").frame
    lift = liftoff_evidence(rep)
    assert lift.shown and "on the ground" in lift.reason


def test_the_cli_says_which_segment_and_why(tmp_path: Path, capsys) -> None:
    frame = simulate_climb("B737", 60000.0, 0.96, duration_s=130, start_alt_ft=2000.0,
                           start_tas_kt=200.0, hold="speed")
    path = tmp_path / "air.csv"
    frame.to_csv(path, index=False)
    out = tmp_path / "out.json"
    assert main(["estimate", "--flight", str(path), "--particles", "2000", "--json",
                 str(out)]) == 0
    text = capsys.readouterr()
    assert re.search(r"mass: longest segment: lowest report [\d,]+ ft above the lowest airport "
                     r"within 10 NM \(EHAM, -11 ft\), \d+ kt: not a lift-off", text.out + text.err)
    mass = json.loads(out.read_text())["mass"]
    assert mass["segment_choice"] == "longest" and "not a lift-off" in mass["segment_reason"]


def test_the_whole_climb_has_no_take_off_piece_without_a_lift_off(tmp_path: Path) -> None:
    frame = simulate_climb("A320", 66000.0, 0.97, duration_s=300, start_alt_ft=2000.0,
                           start_tas_kt=200.0, hold="speed")
    whole = estimate_whole_climb(_flight(frame, tmp_path / "w.csv"), particles=500)
    assert whole.pieces and all(p.segment_choice == "longest" for p in whole.pieces)
    takeoff = simulate_climb("A320", 66000.0, 0.97, duration_s=150, start_alt_ft=0.0,
                             start_tas_kt=160.0, hold="speed", takeoff=True, flap_deg=10.0)
    first = estimate_whole_climb(_flight(takeoff, tmp_path / "t.csv"), particles=500).pieces[0]
    assert first.segment_choice == "takeoff"


def test_a_track_that_lands_is_judged_on_its_start(tmp_path: Path) -> None:
    """A climb first seen 2,000 ft above Schiphol that goes on to land on Schiphol's runway
    (its lowest report is then the landing): still not a lift-off; the same track seen from
    its own runway is one."""
    frame = simulate_climb("B737", 60000.0, 0.96, duration_s=130, start_alt_ft=2000.0,
                           start_tas_kt=200.0, hold="speed")
    landing = frame.iloc[::-1].copy()  # the climb flown back down, after the top
    landing["timestamp"] = frame["timestamp"].max() + 1 + (
        frame["timestamp"].max() - landing["timestamp"].to_numpy())
    landing["altitude"] -= frame["altitude"].iloc[0]  # down to the runway (-11 ft: EHAM 0)
    both = pd.concat([frame, landing], ignore_index=True)
    lift = liftoff_evidence(_flight(both, tmp_path / "lands.csv").frame)
    assert not lift.shown and "not a lift-off" in lift.reason
    up = landing.iloc[::-1].assign(timestamp=frame["timestamp"].to_numpy())
    assert liftoff_evidence(_flight(up, tmp_path / "up.csv").frame).shown


def test_the_takeoff_window_of_a_track_that_lands_lower_is_its_own(tmp_path: Path) -> None:
    """A take-off from a runway at 0 ft that lands 1,000 ft lower: the take-off segment is the
    same as the climb's alone (the landing's runway is not taken for the take-off's)."""
    from core.mass.segment import per_second, takeoff_window

    up = simulate_climb("B737", 60000.0, 0.96, duration_s=130, start_alt_ft=2000.0,
                        start_tas_kt=200.0, hold="speed")
    up["altitude"] -= up["altitude"].iloc[0]  # from the runway
    down = up.iloc[::-1].copy()
    down["timestamp"] = up["timestamp"].max() + 1 + (up["timestamp"].max()
                                                      - down["timestamp"].to_numpy())
    down["altitude"] -= 1000.0 * (down["timestamp"] - down["timestamp"].min()) / (
        down["timestamp"].max() - down["timestamp"].min())
    icao = up["icao24"].iloc[0]
    alone = takeoff_window(per_second(_flight(up, tmp_path / "up.csv"), icao)[0])
    lands = takeoff_window(per_second(_flight(pd.concat([up, down]), tmp_path / "l.csv"),
                                      icao)[0])
    assert alone is not None and lands == alone
