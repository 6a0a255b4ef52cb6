"""``viz-app estimate`` loads only what it uses before its work starts: not scipy.stats (a fifth
of a second), scipy.optimize (a third, only for --tune-wind) or matplotlib (half a second, only
for the reproduction's figures)."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import ROOT

HEAVY = ("scipy.stats", "scipy.optimize", "matplotlib")


def test_the_estimate_command_starts_without_the_heavy_modules() -> None:
    code = ("import sys\n"
            "from viz_app.cli import _estimate_parser\n"
            "_estimate_parser().parse_args(['--flight', 'x.csv'])\n"
            f"print([m for m in {HEAVY!r} if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=120, check=True).stdout.strip()
    assert out == "[]", out
