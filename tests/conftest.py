"""Shared fixtures: paths of the bundled samples and of the shared raw data."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_flights"
SCHIPHOL = SAMPLES / "schiphol_20170111_1200-1300UTC.csv.gz"
SHARED_DATA = ROOT.parent / "shared" / "data"

# Small-matrix BLAS threading only costs time here (see docs/development.md): one thread for the
# tests.
threadpool_limits(1)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# The performance records (core.mass.performance_cache) of this run only, not the user's.
_CACHE = tempfile.mkdtemp(prefix="viz-app-test-cache-")
os.environ.setdefault("VIZ_APP_CACHE_DIR", _CACHE)
atexit.register(shutil.rmtree, _CACHE, True)


def reversed_sample(folder: Path) -> Path:
    """``sample.csv`` with its altitudes reversed in time (climbs flown as descents under the
    same positions and speeds): a file the mass model does not fit, written into ``folder``."""
    import pandas as pd

    frame = pd.read_csv(SAMPLES / "sample.csv")
    frame["altitude"] = frame["altitude"].to_numpy()[::-1]
    path = folder / "reversed.csv"
    frame.to_csv(path, index=False)
    return path


def in_air_c550(folder: Path, seconds: int, name: str = "air.csv", seed: int = 3,
                **extra) -> Path:
    """A Citation II climb first seen in the air (6,300 kg, η 0.99, from 2,500 ft at 170 kt,
    the speed held: no lift-off), ``seconds`` long, written into ``folder``; ``extra`` goes to
    ``simulate_climb`` (``fuel_burn``)."""
    from core.mass import simulate_climb

    path = folder / name
    simulate_climb("C550", 6300.0, 0.99, seed=seed, duration_s=seconds, start_alt_ft=2500.0,
                   start_tas_kt=170.0, hold="speed", **extra).to_csv(path, index=False)
    return path


@pytest.fixture(scope="session")
def schiphol_flight():
    from core.flight import load_flight

    return load_flight(SCHIPHOL)

# Property-based tests draw the same examples every run: no flaky CI.
from hypothesis import settings as _hyp_settings  # noqa: E402

_hyp_settings.register_profile("deterministic", derandomize=True, deadline=None)
_hyp_settings.load_profile("deterministic")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``make test``: ``-n 2 --dist loadgroup``), what goes where: a
    module's tests stay together on one worker (its module fixtures run once), the browser tests
    all on one worker (one Chromium at a time, shared), and they go first, being the longest
    part. Without xdist nothing changes."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        return
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            group = "browser" if item.get_closest_marker("browser") else item.nodeid.split("::")[0]
            item.add_marker(pytest.mark.xdist_group(group))
    items.sort(key=lambda item: item.get_closest_marker("browser") is None)
