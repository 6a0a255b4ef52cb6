"""The console command limits BLAS to one thread itself, without the Makefile's variable."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

# what the installed ``viz-app`` script runs: its entry point, then a numpy BLAS call
PROBE = """
import json, sys
from importlib.metadata import entry_points
if sys.argv[1] == "numpy-first":
    import numpy
if sys.argv[1] != "no-main":
    main = entry_points(group="console_scripts")["viz-app"].load()
    assert main(["estimate"]) == 2  # a usage error, after the limit
import numpy, threadpoolctl
numpy.ones((50, 50)) @ numpy.ones((50, 50))
print(json.dumps([p["num_threads"] for p in threadpoolctl.threadpool_info()
                  if p["user_api"] == "blas"]))
"""


def blas_threads(case: str, **env: str) -> set[int]:
    """Thread counts of the BLAS libraries loaded (numpy's, scipy's)."""
    clean = {k: v for k, v in os.environ.items()
             if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", PROBE, case], cwd=ROOT, capture_output=True,
                         text=True, timeout=120, env={**clean, **env}, check=True)
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: BLAS has one thread anyway")
def test_console_command_sets_one_blas_thread() -> None:
    assert max(blas_threads("no-main")) > 1  # without the command: one per core
    assert blas_threads("main") == {1}
    assert blas_threads("numpy-first") == {1}  # numpy loaded before: threadpoolctl
    assert blas_threads("main", OPENBLAS_NUM_THREADS="2") == {2}  # the user's choice stays


def test_beside_runs_both_at_once_and_returns_both() -> None:
    """Each side waits for the other to start: only two threads at once get past it."""
    import threading

    from core.threads import beside

    started = [threading.Event(), threading.Event()]

    def side(me: int) -> int:
        started[me].set()
        assert started[1 - me].wait(10.0), "the other side never ran at the same time"
        return me

    assert beside(lambda: side(0), lambda: side(1)) == (0, 1)
    assert beside(lambda: 2, lambda: 3, run=False) == (2, 3)


def test_beside_raises_the_backgrounds_error_here() -> None:
    import pytest

    from core.threads import beside

    def fails() -> int:
        raise ValueError("weights must be finite")

    with pytest.raises(ValueError, match="weights must be finite"):
        beside(fails, lambda: 1)
