"""Output files: never through a planted link, nothing left by a killed run, no lost races."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import core.output_file as output_file
from core.errors import ParameterError
from core.output_file import open_output, write_output
from tests.conftest import ROOT, SAMPLES


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


def test_a_planted_link_at_the_temporary_name_is_not_followed(tmp_path, monkeypatch):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    target = tmp_path / "out.json"
    # the attacker knows the next temporary name: the writer must not open it
    names = iter([tmp_path / ".out.json.fixed.part", tmp_path / ".out.json.other.part"])
    monkeypatch.setattr(output_file, "_temporary_name", lambda t: next(names))
    (tmp_path / ".out.json.fixed.part").symlink_to(victim)
    write_output(target, "new\n", "--json")
    assert victim.read_text() == "precious"
    assert target.read_text() == "new\n" and not target.is_symlink()
    # the old fixed name OUT.part as a link, and the target itself a link
    (tmp_path / "out.json.part").symlink_to(victim)
    target.unlink()
    target.symlink_to(victim)
    monkeypatch.undo()
    write_output(target, "newer\n", "--json")
    assert victim.read_text() == "precious" and target.read_text() == "newer\n"
    assert not target.is_symlink()


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError), open_output(target, "--out") as f:
        f.write("half")
        raise RuntimeError("the simulation failed")
    assert target.read_text() == "old" and _leftovers(tmp_path) == []
    with pytest.raises(ParameterError, match=r"--out .*: cannot write"):
        write_output(tmp_path / "no" / "such" / "dir.csv", "x", "--out")
    with pytest.raises(ParameterError, match="is a folder"):
        write_output(tmp_path, "x", "--out")


WRITER = """
import sys, time
import signal
from core.output_file import open_output
# Ctrl-C as in a terminal, even when the test runs in a background job that ignores SIGINT
signal.signal(signal.SIGINT, signal.default_int_handler)
with open_output(sys.argv[1], "--out") as f:
    f.write("partial " * 100000)
    f.flush()
    print("writing", flush=True)
    time.sleep(60)
    f.write("end")
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_killed_run_leaves_no_temporary_file_and_the_old_output(tmp_path, sig):
    target = tmp_path / "out.csv"
    target.write_text("the user's earlier result")
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "writing"
    assert len(_leftovers(tmp_path)) == 1  # the temporary file exists while writing
    proc.send_signal(sig)
    proc.wait(timeout=20)
    assert proc.returncode != 0
    assert _leftovers(tmp_path) == []
    assert target.read_text() == "the user's earlier result"


def test_two_concurrent_writers_never_fail_each_other(tmp_path):
    target = tmp_path / "est.json"
    # the writer of ``viz-app estimate --json``
    script = ("import sys\nfrom pathlib import Path\nfrom viz_app.cli import _write_json\n"
              "for i in range(150):\n"
              "    _write_json(Path(sys.argv[1]), {'w': sys.argv[2], 'i': i, 'pad': 'x' * 20000})"
              "\n")
    procs = [subprocess.Popen([sys.executable, "-c", script, str(target), w], cwd=ROOT,
                              stderr=subprocess.PIPE, text=True) for w in ("a", "b")]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    data = json.loads(target.read_text())  # whole, from one writer
    assert data["w"] in ("a", "b") and data["i"] == 149
    assert _leftovers(tmp_path) == []


def test_estimate_json_through_a_planted_part_link(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    out = tmp_path / "est.json"
    (tmp_path / "est.json.part").symlink_to(victim)
    t = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "viz_app.cli", "estimate", "--flight",
                          str(SAMPLES / "climb_BAW3AK_LFBO.csv"), "--aircraft", "A320",
                          "--particles", "500", "--json", str(out)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert victim.read_text() == "precious"
    assert "mass" in json.loads(out.read_text())
    assert time.perf_counter() - t < 300
