"""``viz-app estimate --flight FOLDER`` on bad parts: one error line naming the part (raised on
a worker, it crosses to the driver whole), exit 2, no traceback."""

from __future__ import annotations

import pickle
from pathlib import Path

import pandas as pd
import pytest

from core import FlightDataError
from tests.conftest import SAMPLES
from viz_app.cli import EXIT_BAD_INPUT, main

pytest.importorskip("dask.dataframe")
pytest.importorskip("pyarrow")


def _refused(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(["estimate", *argv]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    errors = [line for line in err.splitlines() if line.startswith("viz-app: error: ")]
    assert len(errors) == 1 and "Traceback" not in err, err  # beside it: progress bars
    return errors[0]


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    table = pd.read_csv(SAMPLES / "sample.csv")
    (tmp_path / "parts").mkdir()
    table.iloc[:2000].to_csv(tmp_path / "parts" / "a.csv", index=False)
    table.iloc[2000:].to_csv(tmp_path / "parts" / "b.csv", index=False)
    return tmp_path / "parts"


def test_the_file_error_crosses_from_a_worker_whole() -> None:
    e = pickle.loads(pickle.dumps(FlightDataError(Path("p.csv"), "bad", row=3, column="x")))
    assert isinstance(e, FlightDataError) and str(e) == "p.csv, row 3, column 'x': bad"
    assert (e.row, e.column) == (3, "x")


def test_a_part_without_a_required_column_is_named(folder: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    pd.read_csv(folder / "b.csv").drop(columns="latitude").to_csv(folder / "b.csv", index=False)
    err = _refused(["--flight", str(folder), "--workers", "1", "--particles", "1000"], capsys)
    assert "b.csv: missing required column(s) latitude" in err


def test_a_part_of_raw_frames_is_refused(folder: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    (folder / "c.csv").write_text("timestamp,icao24,rawmsg\n1717243201,4840d6,"
                                  "8D4840D6202CC371C32CE0576098\n")
    err = _refused(["--flight", str(folder), "--workers", "1"], capsys)
    assert "c.csv: raw Mode-S frames: parts must hold decoded reports" in err


def test_a_target_not_in_the_parts(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _refused(["--flight", str(folder), "--workers", "1", "--target", "abcdef"], capsys)
    assert "--target abcdef not in the file; aircraft there: " in err


def test_no_parts_and_options_for_parts_alone(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    err = _refused(["--flight", str(tmp_path)], capsys)
    assert "no parts there (files ending in .csv" in err
    err = _refused(["--flight", str(tmp_path / "*.parquet")], capsys)
    assert "no parts there" in err
    err = _refused(["--flight", str(SAMPLES / "sample.csv"), "--workers", "2"], capsys)
    assert "--scheduler and --workers are for a --flight FOLDER of parts" in err
