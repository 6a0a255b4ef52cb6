"""Shared fixtures: paths of the bundled samples and of the shared raw data."""

from __future__ import annotations

import os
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


@pytest.fixture(scope="session")
def schiphol_flight():
    from core.flight import load_flight

    return load_flight(SCHIPHOL)

# Property-based tests draw the same examples every run: no flaky CI.
from hypothesis import settings as _hyp_settings  # noqa: E402

_hyp_settings.register_profile("deterministic", derandomize=True, deadline=None)
_hyp_settings.load_profile("deterministic")
