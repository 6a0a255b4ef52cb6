"""Raw Mode-S frames -> 1 Hz table (core.adsb), against published frames and the real flights.

Known values: the even/odd CPR pair and the velocity frame of "The 1090 MHz Riddle" (J. Sun),
the BDS 5,0 / 6,0 examples of pyModeS' documentation. Frames are moved onto one aircraft
address with a Mode-S CRC written here (generator 0x1FFF409), independently of pyModeS.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pygeomag import GeoMag

from core import adsb
from core.adsb import decode_frames
from core.errors import FlightDataError
from core.flight import load_flight

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
BAW3AK = DATA / "traffic_docs_tutorial_BAW3AK_400f99_LFBO.jsonl.gz"
AFR34ZG = DATA / "traffic_rs1090_full_flight_short_AFR34ZG_393322.jsonl.gz"
COMMB = DATA / "pymodes_sample_data_commb_df20.csv"
needs_data = pytest.mark.skipif(not BAW3AK.exists(), reason="../shared/data not present")

ICAO = 0x40621D
T0 = 1457996400.0  # 2016-03-14 23:00 UTC, the time of the riddle's CPR example
EVEN = "8D40621D58C382D690C8AC2863A7"  # even CPR frame, 38,000 ft
ODD = "8D40621D58C386435CC412692AD6"  # odd CPR frame
VELOCITY = "8D485020994409940838175B284F"  # 159 kt, 182.88 deg, -832 ft/min, NACv 0
BDS60 = "A00004128F39F91A7E27C46ADC21"  # magnetic heading 42.71484375 deg
BDS50 = "A000139381951536E024D4CCF6B5"  # TAS 424 kt, gs 438 kt, true track 114.26 deg


# --- a Mode-S CRC and frame builders, independent of pyModeS ---------------------------------


def _crc24(data: int, nbits: int) -> int:
    """Remainder of data * x^24 modulo the Mode-S generator polynomial."""
    value = data << 24
    for i in range(nbits + 23, 23, -1):
        if value >> i & 1:
            value ^= 0x1FFF409 << (i - 24)
    return value & 0xFFFFFF


def _frame(df: int, head: int, icao: int, me: int) -> str:
    """112-bit frame: DF (5 bits), 3 header bits, 24-bit address or DF20/21 header, 56-bit ME."""
    if df in (17, 18):
        data = (df << 83) | (head << 80) | (icao << 56) | me
        return f"{(data << 24) | _crc24(data, 88):028X}"
    data = (df << 83) | (head << 56) | me  # DF20/21: FS, DR, UM and AC/ID in ``head``
    return f"{(data << 24) | (_crc24(data, 88) ^ icao):028X}"


def _readdress(frame: str, icao: int = ICAO, df: int | None = None) -> str:
    bits = int(frame, 16) >> 24
    me = bits & ((1 << 56) - 1)
    old_df = bits >> 83
    if old_df in (17, 18):
        return _frame(df or old_df, (bits >> 80) & 7, icao, me)
    return _frame(df or old_df, (bits >> 56) & ((1 << 27) - 1), icao, me)


def _velocity(v_east_kt: int, v_north_kt: int, nacv: int = 1) -> str:
    """TC 19 subtype 1 airborne velocity, vertical rate 0, by the bit layout of DO-260."""
    me = 19
    me = me << 3 | 1  # subtype
    me = me << 2  # intent change, IFR
    me = me << 3 | nacv
    me = me << 1 | (v_east_kt < 0)
    me = me << 10 | (abs(v_east_kt) + 1)
    me = me << 1 | (v_north_kt < 0)
    me = me << 10 | (abs(v_north_kt) + 1)
    me = me << 2  # source, sign
    me = me << 9 | 1  # vertical rate 0
    me = me << 10  # reserved, GNSS-baro difference
    return _frame(17, 5, ICAO, me)


def _frames(rows: list[tuple[float, str]]) -> pd.DataFrame:
    return pd.DataFrame({"timestamp": [t for t, _ in rows], "frame": [f for _, f in rows],
                         "line": np.arange(1, len(rows) + 1)})


def _row(table: pd.DataFrame, t: float) -> pd.Series:
    return table.set_index("timestamp").loc[t]


def test_crc_helper_reproduces_real_frames() -> None:
    assert _readdress(EVEN) == EVEN
    assert _readdress(VELOCITY, icao=0x485020) == VELOCITY
    assert _readdress(BDS60, icao=0x48507F) == BDS60


# --- hand-checked values -------------------------------------------------------------------


def test_cpr_pair_gives_the_published_position_and_velocity() -> None:
    table, dropped = decode_frames(_frames([
        (T0, ODD), (T0 + 1.0, _readdress(VELOCITY)), (T0 + 2.0, EVEN)]), Path("riddle"))
    assert list(table["timestamp"]) == [T0, T0 + 1, T0 + 2]  # one row per second
    last = _row(table, T0 + 2)  # the even frame is the newer: its own position
    assert last["latitude"] == pytest.approx(52.25720, abs=1e-5)
    assert last["longitude"] == pytest.approx(3.91937, abs=1e-5)
    assert last["altitude"] == 38000
    mid = _row(table, T0 + 1)
    assert mid["groundspeed"] == pytest.approx(159, abs=1)
    assert mid["track"] == pytest.approx(182.88, abs=0.01)
    assert mid["vertical_rate"] == -832
    assert (table["nacv"] == 0).all()  # carried to every row of the aircraft
    assert math.isnan(_row(table, T0)["groundspeed"])  # no velocity yet at T0
    assert dropped == {}


def test_bds60_heading_is_corrected_to_true_with_the_wmm() -> None:
    track_deg = math.degrees(math.atan2(100, 100))  # 45 deg, 141 kt
    table, dropped = decode_frames(_frames([
        (T0, ODD), (T0 + 0.5, _velocity(100, 100)),
        (T0 + 1.0, _readdress(BDS60, df=21)), (T0 + 2.0, EVEN)]), Path("hdg"))
    row = _row(table, T0 + 1)
    wmm = GeoMag(coefficients_file="wmm/WMM_2015v2.COF").calculate(
        glat=row["latitude"], glon=row["longitude"], alt=0.0, time=2016.2).d
    assert 0.0 < wmm < 3.0  # east declination over the North Sea in 2016
    assert row["heading"] == pytest.approx(42.71484375 + wmm, abs=0.05)
    assert row["track"] == pytest.approx(track_deg, abs=0.01)
    assert dropped == {}


def test_bds50_true_airspeed_kept_when_it_agrees_with_adsb() -> None:
    table, dropped = decode_frames(_frames([
        (T0, ODD), (T0 + 0.5, _velocity(400, -180)),
        (T0 + 1.0, _readdress(BDS50, df=21)), (T0 + 2.0, EVEN)]), Path("tas"))
    assert _row(table, T0 + 1)["tas"] == 424
    assert _row(table, T0 + 2)["tas"] == 424  # held: 1 s old
    assert dropped == {}


def test_bds60_heading_too_far_from_adsb_track_is_dropped() -> None:
    # Track 94.9 deg: 52 deg from the heading, inside pyModeS' 60 deg but outside the 45 deg
    # drift-angle limit here.
    table, dropped = decode_frames(_frames([
        (T0, ODD), (T0 + 0.5, _velocity(200, -17)),
        (T0 + 1.0, _readdress(BDS60, df=21)), (T0 + 2.0, EVEN)]), Path("bad hdg"))
    assert table["heading"].isna().all()
    assert dropped == {adsb.IMPLAUSIBLE: 1}


def test_commb_of_an_unknown_address_is_not_used() -> None:
    table, dropped = decode_frames(_frames([
        (T0, ODD), (T0 + 0.5, _velocity(100, 100)), (T0 + 1.0, BDS60), (T0 + 2.0, EVEN)]),
        Path("other"))
    assert table["heading"].isna().all()
    assert dropped == {adsb.UNCONFIRMED: 1}


def test_crc_failure_is_counted() -> None:
    broken = EVEN[:-1] + ("0" if EVEN[-1] != "0" else "1")
    table, dropped = decode_frames(_frames([(T0, ODD), (T0 + 1, broken), (T0 + 2.0, EVEN)]),
                                   Path("crc"))
    assert dropped == {adsb.CRC: 1}
    assert len(table) == 3


# --- bad input -----------------------------------------------------------------------------


def test_all_non_hex_frames_raise_naming_row_and_column(tmp_path: Path) -> None:
    path = tmp_path / "junk.jsonl"
    path.write_text("".join(json.dumps({"timestamp": 1.0e9 + i, "frame": f"zz{i}"}) + "\n"
                            for i in range(5)))
    with pytest.raises(FlightDataError) as err:
        load_flight(path)
    assert err.value.row == 1 and err.value.column == "frame"
    assert "not hexadecimal" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(FlightDataError, match=r"row 3, column 'frame'.*length"):
        decode_frames(pd.DataFrame({"timestamp": [1.0, 2.0], "frame": ["8D40", "ABCDEF"],
                                    "line": [3, 4]}), path)


def test_no_position_at_all_raises() -> None:
    with pytest.raises(FlightDataError, match="no aircraft position"):
        decode_frames(_frames([(T0, _readdress(VELOCITY))]), Path("velocity only"))


@needs_data
def test_pymodes_commb_sample_has_no_positions(tmp_path: Path) -> None:
    raw = pd.read_csv(COMMB, header=None, names=["ts", "icao", "frame"], encoding="utf-8-sig")
    frames = pd.DataFrame({"timestamp": raw["ts"].astype(float), "frame": raw["frame"],
                           "line": np.arange(1, len(raw) + 1)})
    with pytest.raises(FlightDataError, match="Comm-B-only"):
        decode_frames(frames, COMMB)
    with_header = tmp_path / "commb.csv"
    with_header.write_text("timestamp,icao24,frame\n" + COMMB.read_text(encoding="utf-8-sig"))
    with pytest.raises(FlightDataError, match="Comm-B-only"):
        load_flight(with_header)


@needs_data
def test_pymodes_commb_sample_headerless_through_loader() -> None:
    with pytest.raises(FlightDataError, match="Comm-B-only"):
        load_flight(COMMB)


# --- real flights --------------------------------------------------------------------------


def _jsonl_frames(path: Path) -> pd.DataFrame:
    with gzip.open(path, "rt") as f:
        raw = pd.read_json(f, lines=True, dtype=False)
    return pd.DataFrame({"timestamp": raw["timestamp"].astype(float),
                         "frame": raw["frame"].astype("string"),
                         "line": np.arange(1, len(raw) + 1)})


@pytest.fixture(scope="module")
def baw3ak() -> pd.DataFrame:
    return load_flight(BAW3AK).frame  # its decoding speed: benchmarks/bench_decode.py


@needs_data
def test_baw3ak_climb_to_fl340_with_nacp9_nacv1(baw3ak: pd.DataFrame) -> None:
    table = baw3ak
    assert set(table["icao24"]) == {"400f99"}
    assert (table["timestamp"].diff().dropna() > 0).all()  # one row per second at most
    assert np.allclose(table["timestamp"] % 1.0, 0.0)
    assert (table["nacp"] == 9).all() and (table["nacv"] == 1).all()
    assert set(table["callsign"]) == {"BAW3AK"}
    # Climb: from lift-off (first row above 1,000 ft) to the first row at cruise level.
    lift = table.index[table["altitude"] > 1000].min()
    top = table.index[table["altitude"] >= 33900].min()
    climb = table.loc[lift:top]
    assert 33000 <= table["altitude"].max() <= 35000
    assert 15 * 60 < climb["timestamp"].iloc[-1] - climb["timestamp"].iloc[0] < 40 * 60
    minute = climb.groupby(climb["timestamp"] // 60)["altitude"].median()
    assert (minute.diff().dropna() > -100).all()  # monotone-ish, minute by minute
    both = (climb["tas"].notna() & climb["heading"].notna()).mean()
    assert both > 0.6  # docs/data.md: Comm-B TAS and heading about 68 % of the climb
    drift = ((climb["heading"] - climb["track"] + 180) % 360 - 180).abs()
    assert drift.median() < 10.0  # true heading close to the ground track (drift angle)
    assert (climb["tas"] - climb["groundspeed"]).abs().max() < adsb.TAS_GS_TOL_KT


@needs_data
def test_shuffled_duplicated_and_bad_frames_give_the_same_table() -> None:
    frames = _jsonl_frames(BAW3AK).iloc[20000:32000].reset_index(drop=True)
    clean, clean_dropped = decode_frames(frames, BAW3AK)
    assert len(clean) > 500
    rng = np.random.default_rng(7)
    bad = pd.DataFrame({"timestamp": frames["timestamp"].iloc[:8].to_numpy() + 0.1,
                        "frame": ["not-hex!"] * 5 + ["8D40621D58C3"] * 3,
                        "line": np.arange(len(frames) + 1, len(frames) + 9)})
    noisy = pd.concat([frames, frames.iloc[:100], bad], ignore_index=True)
    noisy = noisy.iloc[rng.permutation(len(noisy))].reset_index(drop=True)
    table, dropped = decode_frames(noisy, BAW3AK)
    pd.testing.assert_frame_equal(table, clean)
    assert dropped[adsb.BAD_HEX] == 5 and dropped[adsb.BAD_LENGTH] == 3
    assert dropped[adsb.DUPLICATE] == clean_dropped.get(adsb.DUPLICATE, 0) + 100


@needs_data
def test_afr34zg_decodes_with_nacv2_and_no_nacp() -> None:
    flight = load_flight(AFR34ZG)
    table = flight.frame
    assert set(table["icao24"]) == {"393322"}
    assert (table["nacv"] == 2).all() and table["nacp"].isna().all()
    assert 34000 <= table["altitude"].max() <= 36000
    assert table["heading"].notna().mean() > 0.5


def _bds60(heading_deg: float, ias_kt: int, mach_raw: int) -> str:
    """BDS 6,0 ME by the bit layout of ICAO Doc 9871 (vertical rates 0, status bits set)."""
    me = 1 << 1 | 0  # heading status, sign (east)
    me = me << 10 | round(heading_deg / (90.0 / 512.0))
    me = me << 1 | 1
    me = me << 10 | ias_kt
    me = me << 1 | 1
    me = me << 10 | mach_raw  # Mach = raw · 2.048 / 512
    me = me << 1 | 1
    me = me << 1 | 0
    me = me << 9  # baro vertical rate 0
    me = me << 1 | 1
    me = me << 1 | 0
    me = me << 9  # inertial vertical rate 0
    return _frame(21, 0, ICAO, me)


def test_temperature_from_mach_and_tas_of_the_same_second() -> None:
    """T = T0 (TAS / (M a0))²: TAS 424 kt (BDS 5,0) and Mach 185·2.048/512 at FL380."""
    mach = 185 * 2.048 / 512.0
    expect_c = 288.15 * (424 * 1852 / 3600 / (mach * 340.294)) ** 2 - 273.15  # −56.9 °C
    table, _ = decode_frames(_frames([
        (T0, ODD), (T0 + 0.5, _velocity(400, -180)), (T0 + 1.0, _readdress(BDS50, df=21)),
        (T0 + 1.2, _bds60(114.0, 250, 185)), (T0 + 2.0, EVEN)]), Path("temp"))
    row = _row(table, T0 + 2)  # Mach 0.8 s and TAS 1.0 s old: the same second
    assert -60.0 < expect_c < -54.0  # near ISA at 38,000 ft (−56.5 °C)
    assert row["temperature"] == pytest.approx(expect_c, abs=0.05)  # Mach to 0.001
    assert row["temperature_source"] == "Mach and TAS"
    assert np.isnan(_row(table, T0 + 1)["temperature"])  # no Mach yet: ISA downstream


def test_temperature_far_from_isa_is_not_taken() -> None:
    """pyModeS' documented BDS 6,0 (Mach 0.42) with a 424 kt TAS would be 670 K: left out."""
    table, _ = decode_frames(_frames([
        (T0, ODD), (T0 + 0.5, _velocity(400, -180)), (T0 + 1.0, _readdress(BDS50, df=21)),
        (T0 + 1.3, _readdress(BDS60, df=21)), (T0 + 2.0, EVEN)]), Path("temp"))
    assert table["temperature"].isna().all()


@needs_data
def test_baw3ak_temperature_from_mach_and_tas_near_isa(baw3ak) -> None:
    table = baw3ak
    known = table[table["temperature"].notna()]
    assert len(known) > 0.5 * len(table)
    assert set(known["temperature_source"]) == {"Mach and TAS"}  # no BDS 4,4 in the file
    isa_c = 15.0 - 0.0065 * np.minimum(known["altitude"] * 0.3048, 11000.0)
    assert abs(float((known["temperature"] - isa_c).median())) < 5.0  # June, Toulouse
