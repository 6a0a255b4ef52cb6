"""Flight data in: formats detected by content, bad input named by file/row/column."""

from __future__ import annotations

import gzip
import json

import numpy as np
import pandas as pd
import pytest

from core.errors import FlightDataError
from core.flight import implied_origin, load_flight
from core.flight_files import read_bytes
from core.geo import from_enu, to_enu

GOOD = """timestamp,icao24,latitude,longitude,altitude,groundspeed,track,tas,heading
1484136000,4CA8EA,52.30,4.76,1000,150,90,140,85
1484136001,4ca8ea,52.30,4.77,1100,150,90,140,85
2017-01-11T12:00:02Z,4ca8ea,52.30,4.78,1200,150,90,140,85
1484136003,3c6444,52.40,4.70,5000,250,180,240,178
"""


def _write(tmp_path, text, name="f.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_project_csv_with_iso_and_unix_times(tmp_path):
    f = load_flight(_write(tmp_path, GOOD))
    assert f.fmt == "project" and len(f.frame) == 4 and not f.dropped
    assert f.frame["timestamp"].iloc[2] == pytest.approx(1484136002.0)
    assert set(f.aircraft) == {"4ca8ea", "3c6444"}  # icao24 normalised to lower case
    assert list(f.frame["timestamp"]) == sorted(f.frame["timestamp"])


def test_shuffled_and_duplicated_file_gives_same_table(tmp_path):
    clean = load_flight(_write(tmp_path, GOOD, "a.csv"))
    lines = GOOD.strip().splitlines()
    rows = lines[1:] + lines[1:3]  # duplicates
    rng = np.random.default_rng(3)
    rng.shuffle(rows)
    messy = load_flight(_write(tmp_path, "\n".join([lines[0], *rows]) + "\n", "b.csv"))
    assert messy.dropped == {"exact duplicates": 2}
    pd.testing.assert_frame_equal(clean.frame, messy.frame)


@pytest.mark.parametrize("word", ["NaN", "nan", "NA", "N/A", "NULL", "null", "None", " ", "-nan"])
def test_missing_value_words_leave_a_cell_missing_not_the_row_dropped(tmp_path, word):
    # other tools write a missing number so (pandas' na_rep, R, SQL, Python); the row stays
    lines = GOOD.splitlines()
    lines[2] = lines[2].replace(",140,85", f",{word},85")  # tas of the second row
    lines[4] = lines[4].replace(",5000,", f",{word},")  # altitude (required) of the fourth
    f = load_flight(_write(tmp_path, "\n".join(lines) + "\n"))
    assert len(f.frame) == 3 and f.dropped == {"missing altitude": 1}
    assert f.frame["tas"].isna().sum() == 1 and f.frame["tas"].notna().sum() == 2


def test_text_in_a_number_column_still_drops_its_row_counted(tmp_path):
    f = load_flight(_write(tmp_path, GOOD.replace("1100,150,90,140", "1100,150,90,fast")))
    assert len(f.frame) == 3 and f.dropped == {"tas does not parse": 1}


def test_missing_words_in_the_typecode_mean_no_type(tmp_path):
    text = GOOD.replace("heading\n", "heading,typecode\n").replace("85\n", "85,B738\n")
    text = text.replace("178\n", "178,NULL\n")
    f = load_flight(_write(tmp_path, text))
    assert set(f.frame["typecode"].dropna()) == {"B738"} and f.frame["typecode"].isna().sum() == 1


@pytest.mark.parametrize(("true", "false"), [("True", "False"), ("t", "f"), ("1", "0")])
def test_onground_flag_words(tmp_path, true, false):
    text = GOOD.replace("heading\n", "heading,onground\n").replace("85\n", f"85,{true}\n")
    text = text.replace("178\n", f"178,{false}\n")
    assert list(load_flight(_write(tmp_path, text)).frame["onground"]) == [1, 1, 1, 0]


def test_json_lines_after_a_byte_order_mark(tmp_path):
    rows = [{"timestamp": 1484136000 + i, "icao24": "4ca8ea", "latitude": 52.3,
             "longitude": 4.76 + 0.01 * i, "altitude": 1000 + 100 * i} for i in range(3)]
    p = tmp_path / "f.jsonl"
    p.write_bytes(b"\xef\xbb\xbf" + "\n".join(json.dumps(r) for r in rows).encode() + b"\n")
    assert len(load_flight(p).frame) == 3


def test_an_address_of_digits_only_keeps_its_leading_zeros(tmp_path):
    text = GOOD.replace("4CA8EA", "004123").replace("4ca8ea", "004123").replace("3c6444", "012345")
    assert set(load_flight(_write(tmp_path, text)).aircraft) == {"004123", "012345"}


def test_a_row_with_too_many_fields_is_counted_and_located(tmp_path):
    lines = GOOD.splitlines()
    lines[3] += ",surplus"  # line 4 of the file
    f = load_flight(_write(tmp_path, "\n".join(lines) + "\n"))
    assert len(f.frame) == 3 and f.rows_in == 4
    assert f.dropped == {"with more fields than the header (first: line 4)": 1}
    assert "dropped 1 row (1 with more fields than the header (first: line 4))" in f.report()


def test_a_trailing_comma_on_every_row_is_read_as_the_clean_file(tmp_path):
    # pandas would otherwise take the first column for the index and shift the rest
    lines = GOOD.splitlines()
    text = "\n".join([lines[0], *(ln + "," for ln in lines[1:])]) + "\n"
    clean = load_flight(_write(tmp_path, GOOD, "clean.csv"))
    pd.testing.assert_frame_equal(load_flight(_write(tmp_path, text)).frame, clean.frame)


def test_a_value_past_the_header_on_every_row_is_one_error(tmp_path):
    lines = GOOD.splitlines()
    text = "\n".join([lines[0], *(ln + ",x" for ln in lines[1:])]) + "\n"
    with pytest.raises(FlightDataError, match=r"row 2: the row has more fields than the "
                                              r"header's 9 names"):
        load_flight(_write(tmp_path, text))


def test_line_numbers_count_blank_lines(tmp_path):
    # the bad timestamp sits on line 6 of the file, after two blank lines
    lines = GOOD.splitlines()
    text = "\n".join([lines[0], "", lines[1], "", lines[2], "noon" + lines[3][10:], lines[4]])
    f = load_flight(_write(tmp_path, text + "\n"))
    assert f.dropped == {"timestamp does not parse": 1}
    every = "\n".join([lines[0], "", "", "noon" + lines[1][10:]]) + "\n"
    with pytest.raises(FlightDataError, match="row 4, column 'timestamp'"):
        load_flight(_write(tmp_path, every, "g.csv"))


def test_opensky_missing_words_and_a_typecode(tmp_path):
    text = ("time,icao24,lat,lon,velocity,heading,vertrate,callsign,onground,baroaltitude,"
            "typecode\n"
            "1484136000,4ca8ea,52.3,4.76,100.0,90.0,NaN,KLM1,f,304.8,a320\n"
            "1484136001,4ca8ea,52.3,4.77,100.0,90.0,5.08,KLM1,f,NULL,a320\n"
            "1484136002,4ca8ea,52.3,4.78,100.0,90.0,5.08,KLM1,f,320.0,a320\n")
    f = load_flight(_write(tmp_path, text))
    assert f.fmt == "opensky" and len(f.frame) == 2  # no altitude: dropped, counted
    assert f.dropped == {"missing altitude": 1}
    assert f.frame["vertical_rate"].isna().sum() == 1  # "NaN": no value, the row kept
    assert set(f.frame["typecode"]) == {"A320"}


@pytest.mark.parametrize("layout", ["semicolons", "semicolons and decimal commas", "tabs"])
def test_spreadsheet_layouts_read_as_the_comma_file(tmp_path, layout):
    rows = [line.split(",") for line in GOOD.strip().splitlines()]
    sep = "\t" if layout == "tabs" else ";"
    if "decimal" in layout:
        rows = [rows[0]] + [[f.replace(".", ",") if f[:1].isdigit() and "T" not in f else f
                             for f in row] for row in rows[1:]]
    text = "\n".join(sep.join(row) for row in rows) + "\n"
    assert ("52,30" in text) == ("decimal" in layout)
    clean = load_flight(_write(tmp_path, GOOD, "clean.csv"))
    pd.testing.assert_frame_equal(load_flight(_write(tmp_path, text)).frame, clean.frame)


def test_opensky_state_vectors_converted(tmp_path):
    text = ("time,icao24,lat,lon,velocity,heading,vertrate,callsign,onground,baroaltitude\n"
            "1484136000,4ca8ea,52.3,4.76,100.0,90.0,5.08,KLM1,False,304.8\n")
    f = load_flight(_write(tmp_path, text))
    row = f.frame.iloc[0]
    assert f.fmt == "opensky"
    assert row["altitude"] == pytest.approx(1000.0)
    assert row["groundspeed"] == pytest.approx(100.0 / 0.514444, rel=1e-4)
    assert row["vertical_rate"] == pytest.approx(1000.0, rel=1e-4)  # 5.08 m/s = 1000 ft/min
    assert row["track"] == 90.0


def test_gzip_is_read(tmp_path):
    p = tmp_path / "f.csv.gz"
    p.write_bytes(gzip.compress(GOOD.encode()))
    assert len(load_flight(p).frame) == 4


def test_gzip_of_several_large_members_reads_as_the_plain_file(tmp_path):
    # each member expands past the MiB read per step: at a member's end zlib leaves the next
    # member's bytes in unconsumed_tail as well as unused_data (before, an endless loop)
    text = GOOD.split("\n", 1)[1] * 30_000  # 4 rows a copy, about 3.6 MB
    half = len(text) // 2
    half = text.index("\n", half) + 1
    plain, parts = tmp_path / "f.csv", tmp_path / "f.csv.gz"
    plain.write_text(GOOD.split("\n", 1)[0] + "\n" + text)
    parts.write_bytes(gzip.compress((GOOD.split("\n", 1)[0] + "\n" + text[:half]).encode())
                      + gzip.compress(text[half:].encode()))
    assert len(gzip.decompress(parts.read_bytes())) == plain.stat().st_size
    assert min(half, len(text) - half) > 1 << 20
    assert read_bytes(parts) == plain.read_bytes()


@pytest.mark.parametrize(("content", "expected"), [
    (None, "file not found"),
    ("", "file is empty"),
    ("timestamp,icao24,latitude,longitude,altitude\n", "header but no data rows"),
    ("timestamp,icao24,latitude\n1,abcdef,52\n", "missing required column(s) longitude, altitude"),
    ("timestamp,icao24,latitude,longitude,altitude\nnoon,abcdef,52,4,1000\n",
     "row 2, column 'timestamp': timestamp does not parse"),
    ("timestamp,icao24,latitude,longitude,altitude\n1,abcdef,north,4,1000\n",
     "row 2, column 'latitude': latitude does not parse"),
    (b"\x00\x01\x02binary\x00", "binary file"),
])
def test_bad_input_one_line_error(tmp_path, content, expected):
    p = tmp_path / "bad.csv"
    if isinstance(content, bytes):
        p.write_bytes(content)
    elif content is not None:
        p.write_text(content)
    with pytest.raises(FlightDataError) as err:
        load_flight(p)
    msg = str(err.value)
    assert "\n" not in msg and "bad.csv" in msg and expected in msg


def test_bad_rows_are_counted_not_silently_dropped(tmp_path):
    text = GOOD + "1484136004,4ca8ea,95.0,4.79,1300,,,,\n1484136005,zzzzzz,52.3,4.8,1400,,,,\n" \
                  "1484136006,4ca8ea,52.3,4.81,,,,,\n"
    f = load_flight(_write(tmp_path, text))
    assert len(f.frame) == 4
    assert f.dropped == {"latitude out of range [-90, 90]": 1, "icao24 not 6 hex digits": 1,
                         "missing altitude": 1}
    assert "dropped 3 rows" in f.report()


def test_enu_round_trip_and_implied_origin(tmp_path):
    e, n, u = to_enu([52.0, 52.5], [4.0, 5.5], [0.0, 3000.0], 52.3, 4.76)
    lat, lon, h = from_enu(e, n, u, 52.3, 4.76)
    np.testing.assert_allclose(lat, [52.0, 52.5], atol=1e-9)
    np.testing.assert_allclose(lon, [4.0, 5.5], atol=1e-9)
    np.testing.assert_allclose(h, [0.0, 3000.0], atol=1e-4)
    # 1° of latitude is about 111.25 km at 52° N
    assert to_enu([53.3], [4.76], [0.0], 52.3, 4.76)[1][0] == pytest.approx(111_250, rel=2e-3)
    table = pd.DataFrame({"latitude": [52.3] * 12 + [53.0], "longitude": [4.76] * 12 + [6.0],
                          "altitude": [200.0] * 12 + [30000.0]})
    assert implied_origin(table) == (52.3, 4.76)


def test_raw_frames_report_progress(tmp_path):
    from tests.conftest import SHARED_DATA

    src = SHARED_DATA / "traffic_docs_tutorial_BAW3AK_400f99_LFBO.jsonl.gz"
    if not src.exists():
        pytest.skip("shared raw frames not present")
    lines = gzip.decompress(src.read_bytes()).decode().splitlines()[20000:32000]
    p = tmp_path / "frames.jsonl"
    p.write_text("\n".join(lines) + "\n")
    calls = []
    f = load_flight(p, progress=lambda done, total: calls.append((done, total)))
    assert f.fmt == "modes" and len(f.frame) > 0
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert calls[-1][0] == calls[-1][1] and len(calls) >= 2


@pytest.mark.parametrize(("text", "expected"), [
    (b"timestamp,icao24\n1,abcdef\n", (",", ".")),
    (b"timestamp;frame\n1717664319.15;8d4840d6202cc371c32ce0576098\n", (";", ".")),
    (b"\xef\xbb\xbftimestamp;icao24;altitude\n1;abcdef;3775,5\n", (";", ",")),
    (b"timestamp\ticao24\n1\tabcdef\n", ("\t", ".")),
    (b"timestamp\n1\n", (",", ".")),  # one column: nothing to split
])
def test_the_layout_is_read_from_the_header_and_first_row(text, expected):
    from core.csv_layout import layout

    form = layout(text, 2)
    assert (form.sep, form.decimal) == expected


def test_the_layout_names_the_first_row_after_blank_lines():
    from core.csv_layout import layout

    form = layout(b"a,b\r\n\r\n\r\n1,2\r\n3,4\r\n", 2)
    assert form.header == "a,b" and form.first_row == (4, "1,2")
    assert layout(b"a,b\n", 2).first_row is None
