"""The machine line at the top of a benchmark's report."""

from __future__ import annotations

from benchmarks import machine
from benchmarks.machine import cpu_model, cpu_ticks, describe

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 26
model name\t: AMD EPYC 9R45
flags\t\t: fpu vme

processor\t: 1
model name\t: AMD EPYC 9R45
"""


def test_cpu_model_is_the_first_model_name() -> None:
    assert cpu_model(CPUINFO) == "AMD EPYC 9R45"


def test_cpu_model_without_a_model_name_falls_back() -> None:
    assert cpu_model("processor\t: 0\nmodel name\t:   \n") != ""


def test_describe_names_the_cores_and_the_compiler_target(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setenv("NUMBA_CPU_NAME", "haswell")
    line = describe()
    assert line.startswith("machine: ")
    assert "(haswell)" in line
    assert " cores, Python 3." in line


STAT = """cpu  111548 534 16160 201800 393 0 164 7167 0 0
cpu0 55000 200 8000 100000 200 0 80 3500 0 0
intr 1 2 3
"""


def test_cpu_ticks_reads_steal_and_the_total() -> None:
    assert cpu_ticks(STAT) == (7167, 111548 + 534 + 16160 + 201800 + 393 + 0 + 164 + 7167)
    assert cpu_ticks("intr 1 2 3\n") is None


def test_steal_share_is_the_stolen_part_of_the_ticks_between(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    readings = iter([(100, 1_000), (130, 1_200)])
    monkeypatch.setattr(machine, "cpu_ticks", lambda: next(readings))
    with machine.Steal() as s:
        pass
    assert s.share == 30 / 200
    assert str(s) == "CPU time stolen by the hypervisor meanwhile: 15%"


def test_steal_without_counters_says_so(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(machine, "cpu_ticks", lambda: None)
    with machine.Steal() as s:
        pass
    assert s.share is None
    assert "not counted" in str(s)
