"""The server's flight library: loads on demand, shares one AppData per (file, own track),
holds a bounded number of files, and reads uploads through the core's reader and its limits."""

from __future__ import annotations

import gzip
import shutil
import threading
from pathlib import Path

import numpy as np
import pytest

from core import FlightDataError, ParameterError
from tests.conftest import SAMPLES
from viz_app.shared.flight_library import (
    GROUND,
    MAX_UPLOADS_PER_OWNER,
    FlightLibrary,
    bundled_samples,
    safe_file_name,
)

SMALL = ("climb_BAW3AK_LFBO.csv", "climb_AFR34ZG_LFPG.csv", "climb_qar_a320.csv")


@pytest.fixture
def library(tmp_path: Path) -> FlightLibrary:
    lib = FlightLibrary(particles=1000, max_files=2, max_entries=3)
    for name in SMALL:
        shutil.copy(SAMPLES / name, tmp_path / name)
        lib.add(tmp_path / name)
    yield lib
    lib.close()


def test_bundled_samples_are_the_flight_files_only() -> None:
    names = {p.name for p in bundled_samples()}
    assert "sample.csv" in names and "schiphol_20170111_1200-1300UTC.csv.gz" in names
    assert "sample_wind_truth.csv" not in names and "ATTRIBUTION.md" not in names


def test_a_file_is_loaded_once_and_shared(library: FlightLibrary) -> None:
    assert library.loads == 0  # nothing read before a tab asks
    got: list[object] = []
    threads = [threading.Thread(target=lambda: got.append(library.get(SMALL[0])))
               for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert library.loads == 1  # four tabs at once: one read
    assert all(g is got[0] for g in got)  # one AppData, so one run cache
    assert library.get(SMALL[0]) is got[0]


def test_the_library_holds_at_most_max_files_least_recent_first(library: FlightLibrary) -> None:
    a = library.get(SMALL[0])
    library.get(SMALL[1])
    library.get(SMALL[0])  # a is now the most recent
    library.get(SMALL[2])  # over max_files=2: SMALL[1] goes, not a
    assert library.held(SMALL[1]) is None
    assert library.held(SMALL[0]) is a and library.held(SMALL[2]) is not None
    assert library.loads == 3
    library.get(SMALL[1])  # asked again: read again
    assert library.loads == 4
    assert library.held(SMALL[0]) is None  # the least recent went this time


def test_another_own_track_reuses_the_flight_and_measures_d_from_it(
        library: FlightLibrary) -> None:
    ground = library.get(SMALL[1])
    icao = ground.target
    assert icao is not None
    own = library.get(SMALL[1], icao)
    assert library.loads == 1  # derived, not read again
    assert own.flight is ground.flight and own.traffic is ground.traffic
    assert own.cache is not ground.cache  # other distances, other runs
    assert own.own.icao24 == icao and ground.own.kind == "ground"
    # eq. 10's d: the aircraft's own reports lie on its track (the track is thinned to at
    # most a few hundred vertices, so within the distance flown between two kept vertices)
    mine = ground.observations.icao24 == icao
    assert mine.any() and np.median(own.d_nm[mine]) < 0.05
    assert np.median(ground.d_nm[mine]) > 1.0  # from the station they are far
    assert library.get(SMALL[1], GROUND) is ground
    with pytest.raises(ParameterError, match="no such aircraft"):
        library.get(SMALL[1], "abcdef")


def test_bounds_count_entries_too() -> None:
    library = FlightLibrary(particles=1000, max_entries=3)
    name = library.add(SAMPLES / "sample.csv")
    d = library.get(name)
    others = [i for i in d.flight.aircraft if i != d.target][:3]
    assert len(others) == 3
    for icao in others:
        library.get(name, icao)
    assert library.held(name) is None  # 4 entries of one file, max_entries=3
    assert library.held(name, others[-1]) is not None
    assert library.loads == 1


def test_an_unknown_name_is_a_one_line_error(library: FlightLibrary) -> None:
    with pytest.raises(FlightDataError, match="not among the files"):
        library.get("../../etc/passwd")


# --- uploads ----------------------------------------------------------------------------------

def test_a_good_upload_is_read_and_listed_for_its_tab_only(library: FlightLibrary) -> None:
    content = (SAMPLES / SMALL[0]).read_bytes()
    name = library.add_upload("../../etc/passwd", content, owner=7)
    assert name.startswith("passwd.csv")
    data = library.get(name)
    assert data.flight.path.parent.parent.name.startswith("viz-app-uploads-")
    assert data.flight.path.name == "passwd.csv"
    reference = library.get(SMALL[0])
    assert len(data.flight.frame) == len(reference.flight.frame)
    assert name in library.names(owner=7) and name not in library.names(owner=8)
    library.forget_owner(7)
    assert name not in library.names(owner=7)
    assert not data.flight.path.exists()  # its bytes are gone from the temporary folder


def test_binary_upload_refused_with_the_core_message(library: FlightLibrary) -> None:
    before = library.names(owner=1)
    with pytest.raises(FlightDataError) as err:
        library.add_upload("evil.csv", bytes(range(256)) * 400, owner=1)
    text = str(err.value)
    assert text.startswith("evil.csv: ") and "\n" not in text
    assert "viz-app-uploads-" not in text  # the temporary folder is not the user's business
    assert "binary" in text or "text" in text
    assert library.names(owner=1) == before
    folder = next(Path(library._folder()).iterdir(), None)
    assert folder is None  # nothing of the refused file is left


def test_a_bad_column_names_the_upload_row_and_column(library: FlightLibrary) -> None:
    bad = b"timestamp,icao24,latitude,longitude\n1,abcdef,52.0,4.0\n"
    with pytest.raises(FlightDataError, match=r"^flight\.csv: .*altitude"):
        library.add_upload("flight.csv", bad, owner=1)


def test_oversize_upload_refused_before_it_is_written(library: FlightLibrary,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("VIZ_APP_MAX_UPLOAD_BYTES", "100000")
    with pytest.raises(FlightDataError, match="over the upload limit of 100,000"):
        library.add_upload("big.csv", b"x" * 100_001, owner=1)
    assert library._upload_dir is None  # no temporary folder was even made


def test_gzip_bomb_refused_at_the_upload_cap(library: FlightLibrary,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("VIZ_APP_MAX_UPLOAD_BYTES", "1000000")
    bomb = gzip.compress(b"timestamp,icao24,latitude,longitude,altitude\n" + b"0" * 5_000_000)
    assert len(bomb) < 1_000_000
    with pytest.raises(FlightDataError, match="VIZ_APP_MAX_UPLOAD_BYTES"):
        library.add_upload("bomb.csv.gz", bomb, owner=1)


def test_a_tab_keeps_its_last_uploads_only(library: FlightLibrary) -> None:
    content = (SAMPLES / SMALL[0]).read_bytes()
    names = [library.add_upload(f"f{i}.csv", content, owner=3)
             for i in range(MAX_UPLOADS_PER_OWNER + 1)]
    mine = library.names(owner=3)
    assert names[0] not in mine and all(n in mine for n in names[1:])


def test_safe_file_name() -> None:
    assert safe_file_name("C:\\Users\\x\\flight data.csv") == "flight_data.csv"
    assert safe_file_name("..") == "upload.csv"
    assert safe_file_name("/dev/zero") == "zero.csv"
    assert safe_file_name("a.csv.gz") == "a.csv.gz"
    assert len(safe_file_name("x" * 500)) <= 84
    html = safe_file_name("<img src=x onerror=alert(1)>.csv")  # shown in the tab's markdown
    assert set(html) <= set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-")


def test_a_file_offered_twice_keeps_its_first_options(tmp_path: Path) -> None:
    lib = FlightLibrary(particles=1000)
    path = SAMPLES / "sample.csv"
    name = lib.add(path, target="46c470", aircraft="A320")
    assert lib.add(path) == name and lib.add_samples().count(name) == 0
    assert lib.source(name).target == "46c470" and lib.source(name).aircraft == "A320"
    copy = tmp_path / "sample.csv"
    shutil.copy(path, copy)
    other = lib.add(copy)  # another file of the same name
    assert other != name and lib.source(other).path == copy


def test_a_pinned_file_stays(library: FlightLibrary) -> None:
    pinned = library.get(SMALL[0])
    library.pin(SMALL[0])
    library.get(SMALL[1])
    library.get(SMALL[2])  # over max_files=2: SMALL[1] goes, the pinned one stays
    assert library.held(SMALL[0]) is pinned and library.held(SMALL[1]) is None
