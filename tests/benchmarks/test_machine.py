"""The machine line at the top of a benchmark's report."""

from __future__ import annotations

from benchmarks.machine import cpu_model, describe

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
