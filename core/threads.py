"""One BLAS thread for this program's work, unless the user chose otherwise.

The wind filter multiplies many small (~90×90) matrices; OpenBLAS's threads only cost time there
(a wind rerun 4× slower with 2 threads on a 2-core machine, once 32–43 s instead of 0.5 s for an
hour). So the command sets ``OPENBLAS_NUM_THREADS=1`` before numpy loads OpenBLAS, and limits
the BLAS pools already loaded (numpy imported first, e.g. by a caller in Python) through
threadpoolctl. A user who sets ``OPENBLAS_NUM_THREADS`` keeps that value.

:func:`beside` runs two pieces of work on two threads at once (the mass filter's serial
resampling beside its predictive check).
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")
U = TypeVar("U")

ENV = "OPENBLAS_NUM_THREADS"


def limit_blas_threads(threads: int = 1) -> bool:
    """Apply the limit of the module docstring; False when the user's variable is kept."""
    if ENV in os.environ:
        return False
    os.environ[ENV] = str(threads)
    if "numpy" in sys.modules:  # OpenBLAS already loaded: the variable comes too late for it
        from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]

        threadpool_limits(limits=threads, user_api="blas")
    return True


def beside(background: Callable[[], T], here: Callable[[], U], run: bool = True) -> tuple[T, U]:
    """(background(), here()), the first on a thread of its own while the second runs on this
    one (``run``; else one after the other, here). For work that releases the GIL (compiled
    code, numpy's loops), so that two cores share it; the background's exception is raised
    here. A thread per call, not a pool: nothing is left behind across ``fork()``."""
    if not run:
        return background(), here()
    box: dict[str, Any] = {}

    def work() -> None:
        try:
            box["result"] = background()
        except BaseException as exc:  # raised on the calling thread below
            box["error"] = exc

    thread = threading.Thread(target=work, name="beside", daemon=True)
    thread.start()
    try:
        mine = here()
    finally:
        thread.join()
    if "error" in box:
        raise box["error"]
    return box["result"], mine
