"""The disk cache of the performance records: what it reads back is what openap gave, a warm
cache spares the openap import, and a bad file or folder costs nothing but the time."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core.mass import performance_cache
from core.mass.performance import Performance, known_types, performance

perf_module = importlib.import_module("core.mass.performance")  # core.mass.performance: a function

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture()
def cache_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("VIZ_APP_CACHE_DIR", str(folder))
    _forget()
    yield folder
    _forget()


def _forget() -> None:
    """Drop the in-process records, so the next call reads the disk (or openap)."""
    perf_module._performance.cache_clear()
    perf_module._polar.cache_clear()


def _same(a: Performance, b: Performance) -> None:
    for field in ("typecode", "name", "oew_kg", "mtow_kg", "wing_area_m2", "cd0", "k", "engine"):
        assert getattr(a, field) == getattr(b, field), field
    for table in ("climb_table", "takeoff_table"):
        x, y = getattr(a, table).values, getattr(b, table).values
        assert x.dtype == y.dtype and x.flags.c_contiguous and y.flags.c_contiguous
        np.testing.assert_array_equal(x, y, err_msg=table)


def test_the_record_read_back_is_openaps_bit_for_bit(cache_dir: Path) -> None:
    code = "A320"
    arrays, fields = perf_module._openap_record(code)  # openap's, no cache involved
    built = perf_module._from_record(code, arrays, fields)
    first = performance(code)  # cold: built from openap and stored
    assert len(list(cache_dir.glob(f"performance-{code}-*.npz"))) == 1
    polar_cold = first.polar(15.0, True)
    _forget()
    second = performance(code)  # warm: read back
    _same(first, built)
    _same(second, built)
    assert second.polar(15.0, True) == polar_cold
    assert (polar_cold.cd0, polar_cold.k) == perf_module._openap_polar(code, 15.0, True)
    assert second.polar() == perf_module.DragPolar(fields["cd0"], fields["k"])


def test_a_warm_cache_spares_the_openap_import(cache_dir: Path) -> None:
    script = ("import sys\n"
              "from core.mass.performance import known_types, performance\n"
              "p = performance('B737')\n"
              "p.polar(10.0, True)\n"
              "assert 'B737' in known_types()\n"
              "print('openap' in sys.modules)\n")
    env = {**os.environ, "VIZ_APP_CACHE_DIR": str(cache_dir), "PYTHONPATH": str(ROOT)}

    def imported_openap() -> bool:
        out = subprocess.run([sys.executable, "-c", script], env=env, cwd=ROOT, check=True,
                             capture_output=True, text=True).stdout
        return out.strip() == "True"

    assert imported_openap()  # cold: openap builds the record and the polar
    assert not imported_openap()  # warm: both read from the cache


def test_known_types_are_openaps_list() -> None:
    from openap import prop

    assert known_types() == sorted(t.upper() for t in prop.available_aircraft())


def test_an_unreadable_record_is_built_again(cache_dir: Path) -> None:
    expected = performance("C550")
    _forget()
    (path,) = cache_dir.glob("performance-C550-*.npz")
    path.write_bytes(b"not a numpy file")
    polars = next(cache_dir.glob("polars-C550-*.json"), None)
    assert polars is None  # no flap polar asked for yet
    _same(performance("C550"), expected)
    _forget()
    np.load(path).close()  # written again, whole
    _same(performance("C550"), expected)


def test_an_unwritable_folder_leaves_the_cache_off(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("the cache folder cannot be made below a file")
    monkeypatch.setenv("VIZ_APP_CACHE_DIR", str(blocker / "cache"))
    _forget()
    try:
        p = performance("B737")
        assert p.polar(5.0, False).cd0 > p.cd0  # computed, not stored
    finally:
        _forget()
    assert blocker.is_file()


def test_the_key_follows_openaps_version(monkeypatch: pytest.MonkeyPatch) -> None:
    grid = (np.arange(3.0),)
    now = performance_cache.key(grid)
    assert performance_cache.key((np.arange(4.0),)) != now  # another grid
    monkeypatch.setattr(performance_cache.importlib.metadata, "version", lambda _: "0.0.1")
    assert performance_cache.key(grid) != now
