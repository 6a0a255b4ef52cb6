"""A file in parts read on Dask gives what the parts joined into one file give: the same
reports of every aircraft, counts, origin, wind observations and mass target, and through
``viz-app estimate`` the same JSON, byte for byte. The parts are cut across aircraft and in
every format a part may have, with the faults one file may have (a stray timestamp, exact
duplicates, bad values)."""

from __future__ import annotations

import gzip
import io
import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from core.flight import load_flight
from core.flight_times import FAR_IN_TIME
from core.mass.target import pick_target
from core.wind.observations import wind_observations
from tests.conftest import SAMPLES, SCHIPHOL

pytest.importorskip("dask.dataframe")
pytest.importorskip("pyarrow")

from core.parts_on_dask import PartsFlight, merged_counts, read_parts


@pytest.fixture(scope="module")
def client() -> Iterator[object]:
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                           dashboard_address="127.0.0.1:0")  # its HTTP server: loopback
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def _faulty(table: pd.DataFrame) -> pd.DataFrame:
    """The table with a stray row at 1970, exact duplicates and bad values, its rows shuffled."""
    rng = np.random.default_rng(7)
    stray = table.iloc[[10]].assign(timestamp=3.0)
    dup = table.iloc[rng.choice(len(table), 25, replace=False)]
    bad = table.iloc[[20, 21]].assign(latitude=[95.0, np.nan])
    out = pd.concat([table, stray, dup, bad], ignore_index=True)
    return out.iloc[rng.permutation(len(out))].reset_index(drop=True)


def _jsonl(table: pd.DataFrame, path: Path) -> None:
    rows = table.astype(object).where(table.notna(), None)
    with (gzip.open(path, "wt") if path.suffix == ".gz" else path.open("w")) as f:
        f.writelines(json.dumps(r) + "\n" for r in rows.to_dict("records"))  # floats exact


def _split(table: pd.DataFrame, folder: Path, kind: str) -> Path:
    """``table`` in four parts, and the same rows joined as one file in the parts' order:
    "text", CSV and gzip CSV parts and a Parquet part holding what pandas reads from its CSV
    text, against the joined CSV; "json", JSON-lines parts against joined JSON lines. (A
    number in a CSV and the double in a Parquet file may differ in its last bit: the CSV
    parser is not exact.)"""
    folder.mkdir()
    cuts = [table.iloc[c] for c in np.array_split(np.arange(len(table)), 4)]
    if kind == "json":
        for i, (part, suffix) in enumerate(zip(cuts, (".jsonl", ".jsonl.gz") * 2, strict=True)):
            _jsonl(part, folder / f"p{i}{suffix}")
        joined = folder.parent / "joined.jsonl"
        _jsonl(table, joined)
        return joined
    texts = [part.to_csv(index=False) for part in cuts]
    (folder / "p0.csv").write_text(texts[0])
    with gzip.open(folder / "p1.csv.gz", "wt") as f:
        f.write(texts[1])
    pd.read_csv(io.StringIO(texts[2])).to_parquet(folder / "p2.parquet", index=False)
    (folder / "p3.csv").write_text(texts[3])
    joined = folder.parent / "joined.csv"
    joined.write_text(texts[0] + "".join(t.split("\n", 1)[1] for t in texts[1:]))
    return joined


@pytest.fixture(scope="module", params=["text", "json"])
def schiphol(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory,
             client: object) -> tuple[PartsFlight, object]:
    root = tmp_path_factory.mktemp("schiphol")
    joined = _split(_faulty(pd.read_csv(SCHIPHOL)), root / "parts", request.param)
    return read_parts(root / "parts", client), load_flight(joined)


def test_every_aircraft_read_as_in_one_file(schiphol: tuple[PartsFlight, object]) -> None:
    parts, one = schiphol
    assert parts.names == one.aircraft and parts.origin == one.origin
    assert parts.rows_in == one.rows_in and parts.reports == len(one.frame)
    assert parts.dropped == dict(one.dropped)
    assert parts.dropped[FAR_IN_TIME] == 1 and parts.dropped["exact duplicates"] >= 25
    whole = parts.flight_of(parts.names).frame
    pd.testing.assert_frame_equal(whole.astype({c: str for c in ("callsign", "typecode")}),
                                  one.frame.astype({c: str for c in ("callsign", "typecode")}),
                                  check_exact=True)
    far = [n for n in parts.notes if n.startswith("far in time")]
    assert len(far) == 1 and "at 1970-01-01 00:00:03 UTC" in far[0]
    assert far[0].startswith("far in time: p") and " line " in far[0]  # the part named


def test_wind_observations_and_target_as_in_one_file(
        schiphol: tuple[PartsFlight, object]) -> None:
    parts, one = schiphol
    expected = wind_observations(one)
    got = parts.observations
    for name in ("t", "alt_ft", "east_m", "north_m", "speed_ms", "direction_deg", "u_ms",
                 "v_ms", "derived"):
        np.testing.assert_array_equal(getattr(got, name), getattr(expected, name))
    assert list(got.icao24) == list(expected.icao24)
    assert got.rejected == expected.rejected
    assert parts.target(None, fallback=True) == pick_target(one)


def test_counts_keep_the_order_of_the_checks() -> None:
    merged = merged_counts([{"a": 1, "c": 2}, {"b": 1, "c": 1}, {"a": 1, "b": 2}])
    assert merged == {"a": 2, "b": 3, "c": 3} and list(merged) == ["a", "b", "c"]


def _estimate(argv: list[str], out: Path, capsys: pytest.CaptureFixture[str]) -> str:
    from viz_app.cli import main

    assert main(["estimate", *argv, "--particles", "2000", "--json", str(out)]) == 0
    return capsys.readouterr().out


def test_estimate_on_parts_writes_the_json_of_one_file(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    joined = _split(_faulty(pd.read_csv(SAMPLES / "sample.csv")), tmp_path / "parts",
                    "text")
    text = _estimate(["--flight", str(tmp_path / "parts"), "--workers", "2"],
                     tmp_path / "parts.json", capsys)
    assert "4 parts, project format" in text and "mass: 48a737" in text
    _estimate(["--flight", str(joined)], tmp_path / "one.json", capsys)
    got, expected = (json.loads((tmp_path / n).read_text()) for n in ("parts.json", "one.json"))
    assert got == expected and "wind" in got and "mass" in got
