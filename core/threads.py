"""One BLAS thread for this program's work, unless the user chose otherwise.

The wind filter multiplies many small (~90×90) matrices; OpenBLAS's threads only cost time there
(a wind rerun 4× slower with 2 threads on a 2-core machine, once 32–43 s instead of 0.5 s for an
hour). So the command sets ``OPENBLAS_NUM_THREADS=1`` before numpy loads OpenBLAS, and limits
the BLAS pools already loaded (numpy imported first, e.g. by a caller in Python) through
threadpoolctl. A user who sets ``OPENBLAS_NUM_THREADS`` keeps that value.
"""

from __future__ import annotations

import os
import sys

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
