"""Hostile and oversized flight files: each is generated here and answered with one line.

Every case is a file an attacker or a careless export could produce; the reader must refuse it
(or read it, saying what it did) before spending memory or time on it.
"""

from __future__ import annotations

import gzip
import os
import threading
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from core.errors import FlightDataError
from core.flight import load_flight
from core.flight_files import BOMB_MIN_BYTES
from core.mass.segment import per_second
from tests.conftest import SAMPLES

HEADER = "timestamp,icao24,latitude,longitude,altitude\n"


def _rows(n: int, t0: float = 1_717_243_200.0, icao: str = "abcdef") -> list[str]:
    return [f"{t0 + k:.0f},{icao},52.{k % 90:02d},4.7,{1000 + 10 * k}" for k in range(n)]


def _write(tmp_path: Path, text: str, name: str = "f.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _one_line(exc: pytest.ExceptionInfo[FlightDataError]) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def _refused(path: Path) -> tuple[str, int]:
    """The one-line refusal of ``path`` and the peak of traced allocations on the way to it."""
    tracemalloc.start()
    try:
        with pytest.raises(FlightDataError) as exc:
            load_flight(path)
        return _one_line(exc), tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_infinite_and_implausible_timestamps_are_dropped_and_counted(tmp_path):
    rows = _rows(20)
    rows[3] = "inf,abcdef,52.1,4.7,1000"
    rows[4] = "-inf,abcdef,52.1,4.7,1000"
    rows[5] = "-5000,abcdef,52.1,4.7,1000"
    rows[6] = "1e15,abcdef,52.1,4.7,1000"  # with most rows in seconds: a stray µs value
    f = load_flight(_write(tmp_path, HEADER + "\n".join(rows) + "\n"))
    assert len(f.frame) == 16
    assert f.dropped == {"timestamp not finite": 2, "timestamp out of range [1970, 2100)": 2}
    assert np.isfinite(f.frame["timestamp"]).all()


@pytest.mark.parametrize(("factor", "unit"), [(1e3, "milliseconds"), (1e6, "microseconds")])
def test_millisecond_and_microsecond_files_are_converted_and_said(tmp_path, factor, unit):
    text = HEADER + "".join(
        f"{(1_717_243_200 + k) * int(factor)},abcdef,52.3,4.7,{1000 + k}\n" for k in range(10))
    f = load_flight(_write(tmp_path, text))
    assert f.frame["timestamp"].iloc[0] == 1_717_243_200.0
    assert f"timestamps read as unix {unit}" in f.report()


def test_a_stray_early_report_does_not_lay_out_decades_of_seconds(tmp_path):
    # one report at t = 0 (1970) among an aircraft's reports of 2024: 54 years apart
    text = (SAMPLES / "sample.csv").read_text().splitlines()
    head, first = text[0], text[1].split(",")
    stray = ",".join(["0", *first[1:]])
    path = _write(tmp_path, "\n".join([head, stray, *text[1:]]) + "\n")
    flight = load_flight(path)
    tracemalloc.start()
    sec, _ = per_second(flight, first[1])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    span = len(flight.track(first[1]))
    assert len(sec) < 2 * span + 10_000  # not 1.7e9 rows
    assert peak < 200e6


@pytest.mark.parametrize(("text", "needle"), [
    ('[{"timestamp": 1, "icao24": "abcdef"}]\n', "a JSON array; expected JSON lines"),
    ('{"a": ' * 50 + "1" + "}" * 50 + "\n", "JSON nested 50 levels deep"),
    ("[" * 200_000 + "]" * 200_000 + "\n", "a JSON array"),
    ('{"x": ' + "[" * 200_000 + "]" * 200_000 + "}\n", "nested 200001 levels"),
])
def test_json_arrays_and_deep_nesting_are_refused(tmp_path, text, needle):
    with pytest.raises(FlightDataError) as exc:
        load_flight(_write(tmp_path, text, "f.jsonl"))
    assert needle in _one_line(exc)


def test_only_regular_files_are_read(tmp_path):
    with pytest.raises(FlightDataError) as exc:
        load_flight(tmp_path)
    assert "is a folder" in _one_line(exc)
    if os.path.exists("/dev/zero"):
        with pytest.raises(FlightDataError) as exc:
            load_flight("/dev/zero")
        assert "is a device" in _one_line(exc)
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    result: list[BaseException] = []
    worker = threading.Thread(target=lambda: _catch(result, fifo), daemon=True)
    worker.start()
    worker.join(timeout=10)
    if worker.is_alive():  # a reader blocked on the pipe: unblock it, then fail
        with open(fifo, "w"):
            pass
        pytest.fail("reading a FIFO blocked")
    assert isinstance(result[0], FlightDataError) and "named pipe" in str(result[0])


def _catch(out: list[BaseException], path: Path) -> None:
    try:
        load_flight(path)
    except BaseException as exc:
        out.append(exc)


def test_a_gzip_bomb_is_refused_before_it_is_expanded(tmp_path, monkeypatch):
    monkeypatch.setenv("VIZ_APP_MAX_BYTES", str(8 << 20))
    line = b"1717243200,abcdef,52.3,4.7,1000\n"
    raw = HEADER.encode() + line * ((64 << 20) // len(line))  # 64 MiB of valid CSV
    path = tmp_path / "bomb.csv.gz"
    path.write_bytes(gzip.compress(raw, compresslevel=9))
    del raw
    assert path.stat().st_size < 1 << 20
    text, peak = _refused(path)
    assert "decompresses to more than 8,388,608 bytes" in text
    assert peak < 3 * (8 << 20)  # stopped at the cap, not after 64 MiB


def test_row_and_column_caps_apply_before_parsing(tmp_path, monkeypatch):
    monkeypatch.setenv("VIZ_APP_MAX_ROWS", "100")
    with pytest.raises(FlightDataError) as exc:
        load_flight(_write(tmp_path, HEADER + "\n".join(_rows(500)) + "\n"))
    assert "more than 100 lines, the row limit (VIZ_APP_MAX_ROWS)" in _one_line(exc)
    monkeypatch.delenv("VIZ_APP_MAX_ROWS")
    wide = HEADER.strip() + "," + ",".join(f"c{i}" for i in range(500_000)) + "\n"
    path = _write(tmp_path, wide + "1,abcdef,52,4,1000" + "," * 500_000 + "\n")
    t = time.perf_counter()
    with pytest.raises(FlightDataError) as exc:
        load_flight(path)
    assert "500,005 columns, over the limit of 200" in _one_line(exc)
    assert time.perf_counter() - t < 10.0  # refused from the header, not parsed for minutes


def _gzip_of(path: Path, piece: bytes, total: int, head: bytes = b"") -> Path:
    """A gzip file of ``head`` then ``piece`` repeated to ``total`` bytes, written in pieces."""
    with gzip.open(path, "wb", compresslevel=9) as f:
        f.write(head)
        block = piece * max(1, (1 << 20) // len(piece))
        for _ in range(total // len(block)):
            f.write(block)
    return path


@pytest.mark.parametrize(("shape", "needle", "total", "stop"), [
    ("one endless field", "line 2 is longer than 1,048,576 bytes", 24 << 20, 1 << 20),
    ("valid rows", "a compression bomb", 160 << 20, BOMB_MIN_BYTES),
    ("many members", "a compression bomb", 160 << 20, BOMB_MIN_BYTES),
    ("one endless JSON line", "line 1 is longer than 1,048,576 bytes", 24 << 20, 1 << 20),
])
def test_bombs_are_refused_as_they_expand(tmp_path, shape, needle, total, stop):
    # text far under the default 4 GiB byte cap: the reader must stop where ``stop`` says
    path = tmp_path / "bomb.gz"
    if shape == "one endless field":
        _gzip_of(path, b"9" * 4096, total, head=HEADER.encode() + b"1717243200,abcdef,")
    elif shape == "valid rows":
        _gzip_of(path, b"1717243200,abcdef,52.3,4.7,1000\n", total, head=HEADER.encode())
    elif shape == "many members":
        member = gzip.compress(b"1717243200,abcdef,52.3,4.7,1000\n" * 30_000, compresslevel=9)
        with path.open("wb") as f:
            f.write(gzip.compress(HEADER.encode()))
            for _ in range(total // (30_000 * 32)):
                f.write(member)
    else:
        _gzip_of(path, b'"x": 1, ' * 512, total, head=b'{"timestamp": 1717243200, ')
    assert path.stat().st_size < total / 100
    t = time.perf_counter()
    text, peak = _refused(path)
    assert needle in text
    # stopped near ``stop`` (plus one 16 MiB piece of text), not after all of ``total``
    assert peak < 2 * stop + (20 << 20) < total
    assert time.perf_counter() - t < 20


def test_a_plain_file_of_one_endless_line_is_refused_as_it_is_read(tmp_path):
    path = tmp_path / "long.csv"
    with path.open("wb") as f:
        f.write(HEADER.encode())
        for _ in range(64):
            f.write(b"9" * (1 << 20))
    text, peak = _refused(path)
    assert "line 2 is longer than 1,048,576 bytes" in text
    assert peak < 40 << 20  # one read piece (16 MiB) and the line so far, not 64 MiB
