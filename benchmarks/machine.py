"""One line naming the machine a benchmark ran on, printed at the top of its report.

The figures move with the host as much as with the code: on the same 2-core machine kind the
1M-particle step has measured 37 ms one day and 62 ms another, the numpy step beside it about
the same both days. So each report says which processor it ran on.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path


def cpu_model(cpuinfo: str | None = None) -> str:
    """The processor's model name from ``/proc/cpuinfo`` (or ``platform.processor()``)."""
    if cpuinfo is None:
        path = Path("/proc/cpuinfo")
        cpuinfo = path.read_text(encoding="utf-8", errors="replace") if path.exists() else ""
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "model name" and value.strip():
            return value.strip()
    return platform.processor() or "unknown processor"


def compiler_target() -> str:
    """LLVM's name for this processor (the code numba compiles for), or "" without numba."""
    try:
        import llvmlite.binding as llvm
    except ImportError:  # pragma: no cover - depends on the installation
        return ""
    return str(os.environ.get("NUMBA_CPU_NAME") or llvm.get_host_cpu_name())


def describe() -> str:
    """'machine: AMD EPYC (znver5), 2 cores, Python 3.11.7'."""
    target = compiler_target()
    cpu = f"{cpu_model()} ({target})" if target else cpu_model()
    return (f"machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()}")
