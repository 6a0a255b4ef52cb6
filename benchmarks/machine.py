"""What the machine was while a benchmark ran: which processor, and how much of it was taken.

The same 2-core machine has given the 1M-particle step 37 ms and 60 ms within an hour: it is a
virtual machine, and when its host is busy the hypervisor takes CPU time from it ("steal",
``/proc/stat``), most of all from a run on both cores. So a report names the processor and the
share of CPU time stolen while it measured (:class:`Steal`).
"""

from __future__ import annotations

import os
import platform
from pathlib import Path
from types import TracebackType

STAT = Path("/proc/stat")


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
    """'machine: AMD EPYC (znver5), 2 cores, Python 3.11.7, Linux'."""
    target = compiler_target()
    cpu = f"{cpu_model()} ({target})" if target else cpu_model()
    return (f"machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()}")


def cpu_ticks(stat: str | None = None) -> tuple[int, int] | None:
    """(stolen, all) clock ticks of every CPU so far, from the ``cpu`` line of ``/proc/stat``
    (user nice system idle iowait irq softirq steal …); None where there is no such file."""
    if stat is None:
        if not STAT.exists():
            return None
        stat = STAT.read_text(encoding="utf-8")
    for line in stat.splitlines():
        fields = line.split()
        if fields and fields[0] == "cpu" and len(fields) >= 9:
            ticks = [int(f) for f in fields[1:9]]
            return ticks[7], sum(ticks)
    return None


class Steal:
    """``with Steal() as s: …``, then ``s.share``: the part of the CPU time that the hypervisor
    took from this machine meanwhile (0–1; None where the system does not count it)."""

    def __init__(self) -> None:
        self.share: float | None = None
        self._start: tuple[int, int] | None = None

    def __enter__(self) -> Steal:
        self._start = cpu_ticks()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        end = cpu_ticks()
        if self._start is not None and end is not None and end[1] > self._start[1]:
            self.share = (end[0] - self._start[0]) / (end[1] - self._start[1])

    def __str__(self) -> str:
        if self.share is None:
            return "CPU time stolen by the hypervisor: not counted here"
        return f"CPU time stolen by the hypervisor meanwhile: {self.share:.0%}"
