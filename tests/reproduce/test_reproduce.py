"""``viz-app reproduce``: seeds, worker-independent results, resume after a kill, bad scheduler,
and the reports with the papers' numbers beside the project's (CI-sized runs)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reproduce.runner import (
    Round,
    computation_order,
    dask_client,
    round_seed,
    run_rounds,
)
from viz_app.cli import main

pytestmark = pytest.mark.slow


def _square(*, seed: int, scale: float) -> dict[str, float]:
    return {"value": scale * (seed % 1000)}


def test_round_seed_depends_only_on_the_round() -> None:
    a = round_seed("table_v", "n2", 7)
    assert a == round_seed("table_v", "n2", 7)
    others = {round_seed("table_v", "n2", 8), round_seed("table_v", "n3", 7),
              round_seed("va", "n2", 7)}
    assert a not in others and len(others) == 3
    assert 0 <= a < 2**63


def test_rounds_are_computed_round_major_so_a_partial_run_is_balanced() -> None:
    rounds = [Round(e, m, i, _square, {"scale": 1.0})
              for e in ("va", "table_v") for m in ("n1", "n2") for i in range(3)]
    order = [(r.index, r.experiment, r.model) for r in computation_order(rounds)]
    first_four = order[:4]
    assert {i for i, _, _ in first_four} == {0}
    assert sorted(first_four) == sorted((0, e, m) for e in ("va", "table_v")
                                        for m in ("n1", "n2"))
    assert sorted(order) == sorted((r.index, r.experiment, r.model) for r in rounds)


def test_rounds_identical_with_one_and_two_workers(tmp_path: Path) -> None:
    rounds = [Round("x", m, i, _square, {"scale": 2.0}) for m in ("a", "b") for i in range(6)]
    results = []
    for workers in (1, 2):
        with dask_client(None, workers) as client:
            records, computed = run_rounds(rounds, tmp_path / str(workers), client)
        assert computed == len(rounds)
        results.append([{k: v for k, v in r.items() if k != "wall_s"} for r in records])
    assert results[0] == results[1]
    assert [r["result"]["value"] for r in results[0]] == [
        2.0 * (round_seed("x", m, i) % 1000) for m in ("a", "b") for i in range(6)]


def _malloc_env() -> tuple[str | None, str | None]:
    return os.environ.get("MALLOC_TRIM_THRESHOLD_"), os.environ.get("MALLOC_ARENA_MAX")


def test_local_workers_keep_their_memory_between_steps() -> None:
    """Dask's MALLOC_TRIM_THRESHOLD_ made a 1M-particle round 1.7× slower (docs/reproduce.md)."""
    with dask_client(None, 1) as client:
        assert client.submit(_malloc_env, pure=False).result() == (None, "1")


def test_a_dask_worker_keeps_freed_memory() -> None:
    """Any `dask worker` has Dask's MALLOC_TRIM_THRESHOLD_: a round sets glibc's thresholds
    (in a child process: the thresholds stay for the life of the process)."""
    import ctypes.util

    glibc = sys.platform.startswith("linux") and ctypes.util.find_library("c") is not None
    code = "from reproduce.runner import keep_freed_memory; print(keep_freed_memory())"
    for trim, applied in ((None, False), ("65536", glibc)):
        env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
        if trim is not None:
            env["MALLOC_TRIM_THRESHOLD_"] = trim
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=120, check=True).stdout.strip()
        assert out == str(applied), (trim, out)


def _run(args: list[str]) -> int:
    return main(["reproduce", *args])


def test_wind_report_resumes_after_a_kill_and_matches_a_clean_run(tmp_path: Path,
                                                                  capsys) -> None:
    clean, killed = tmp_path / "clean", tmp_path / "killed"
    common = ["wind", "--quick", "--rounds", "3"]
    assert _run([*common, "--workers", "1", "--out", str(clean)]) == 0
    report = (clean / "report.md").read_text()
    assert "0.67" in report and "filtered" in report and "persistence" in report
    for png in ("fig12_bin_traces.png", "fig13_profile_rms.png"):
        assert (clean / png).stat().st_size > 10_000

    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "viz_app.cli", "reproduce", *common, "--workers", "2", "--out",
         str(killed)], env=env, start_new_session=True, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL)
    rounds_dir = killed / "rounds"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list(rounds_dir.glob("*/*/*.json"))) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p: p.stat().st_mtime_ns for p in rounds_dir.glob("*/*/*.json")}
    assert 2 <= len(before) < 9, "the run was not killed midway"
    assert not (killed / "results.json").exists()

    # --report-only: a report of the rounds so far, marked partial, nothing computed
    assert _run([*common, "--report-only", "--out", str(killed)]) == 0
    assert f"Partial report: {len(before)} of 9 rounds" in (killed / "report.md").read_text()
    partial = json.loads((killed / "results.json").read_text())
    assert len(partial["rounds"]) == len(before)
    assert {p: p.stat().st_mtime_ns for p in rounds_dir.glob("*/*/*.json")} == before

    assert _run([*common, "--workers", "2", "--out", str(killed)]) == 0
    assert all(p.stat().st_mtime_ns == t for p, t in before.items()), "a finished round reran"
    assert len(list(rounds_dir.glob("*/*/*.json"))) == 9
    a = json.loads((clean / "results.json").read_text())
    b = json.loads((killed / "results.json").read_text())
    assert a == b
    assert "from an earlier run" in capsys.readouterr().err


def test_bad_scheduler_address_is_one_line_and_quick(tmp_path: Path, capsys) -> None:
    t = time.monotonic()
    assert _run(["wind", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "a")]) == 2
    assert time.monotonic() - t < 20
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("viz-app: error: --scheduler tcp://127.0.0.1:9")
    assert _run(["wind", "--scheduler", "localhost", "--out", str(tmp_path / "b")]) == 2
    assert "expected tcp://HOST:PORT" in capsys.readouterr().err


BLOCK_DASK = """
import sys
from importlib.abc import MetaPathFinder

class NoDask(MetaPathFinder):  # an install without the `reproduce` extra
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("dask", "distributed"):
            raise ModuleNotFoundError(f"No module named {name!r}")
        return None

sys.meta_path.insert(0, NoDask())
from viz_app.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_without_the_reproduce_extra_it_names_the_extra(tmp_path: Path) -> None:
    for experiment in ("wind", "mass"):
        out = tmp_path / experiment
        done = subprocess.run([sys.executable, "-c", BLOCK_DASK, "reproduce", experiment,
                               "--quick", "--out", str(out)], capture_output=True, text=True,
                              timeout=120, cwd=Path(__file__).resolve().parents[2])
        assert done.returncode == 2, done.stderr
        err = done.stderr.strip().splitlines()
        assert len(err) == 1 and "pip install 'viz-app[reproduce]'" in err[0], done.stderr
        assert not out.exists()


def test_report_only_without_a_run_is_one_line(tmp_path: Path, capsys) -> None:
    assert _run(["wind", "--quick", "--report-only", "--out", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no run of `viz-app reproduce` there" in err[0]
    assert not (tmp_path / "none").exists()


def test_out_of_another_configuration_is_refused(tmp_path: Path, capsys) -> None:
    out = tmp_path / "r"
    out.mkdir()
    (out / "config.json").write_text(json.dumps({"experiment": "mass", "particles": 5}))
    assert _run(["mass", "--quick", "--rounds", "1", "--particles", "200", "--out",
                 str(out)]) == 2
    assert "another configuration" in capsys.readouterr().err


def test_mass_report_has_table_v_beside_the_paper(tmp_path: Path) -> None:
    out = tmp_path / "m"
    assert _run(["mass", "--quick", "--rounds", "1", "--particles", "300", "--workers", "2",
                 "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    for paper_value in ("2,512", "2,840", "4,077", "7,427", "4.6 %"):
        assert paper_value in report
    results = json.loads((out / "results.json").read_text())
    exps = {(r["experiment"], r["model"]) for r in results["rounds"]}
    assert {("table_v", m) for m in ("n1", "n2", "n3", "n4")} <= exps
    assert ("real", "climb_fuelflow_a320") in exps
    for m in ("n1", "n2", "n3", "n4"):
        row = results["summary"]["table_v"][m]
        assert row["two_sigma_m_kg"] > 0 and 0 < row["two_sigma_eta"] < 1
    for png in ("fig3_va_distributions.png", "table_v_uncertainty.png", "fig9_eta_vs_mass.png",
                "fig11_mass_eta.png", "vi_real_errors.png"):
        assert (out / png).stat().st_size > 10_000

    # a partial report of a run that has Table V rounds only: its tables and figures, no error
    for exp in ("va", "real"):
        shutil.rmtree(out / "rounds" / exp)
    for png in out.glob("*.png"):
        png.unlink()
    assert _run(["mass", "--quick", "--rounds", "1", "--particles", "300", "--report-only",
                 "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    assert "Partial report: 4 of " in report and "2,840" in report
    assert sorted(p.name for p in out.glob("*.png")) == ["fig9_eta_vs_mass.png",
                                                          "table_v_uncertainty.png"]
