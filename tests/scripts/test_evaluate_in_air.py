"""scripts/evaluate_in_air.py: its cases lie inside each type's limits, and a small run reports
every case in its table and its summary."""

from __future__ import annotations

import numpy as np

from core.mass import eta_min, performance
from scripts.evaluate_in_air import draw_cases, main


def test_cases_are_inside_the_limits_and_the_band() -> None:
    cases = draw_cases(("B737", "C550"), 3, seed=4)
    assert len(cases) == 2 * 3 * 3
    for c in cases:
        perf = performance(c.typecode)
        assert perf.oew_kg < c.mass_kg < perf.mtow_kg
        assert float(eta_min(np.float64(c.mass_kg), perf)) < c.eta <= 1.0
        assert 0.0 < c.band <= 1.0 and 1500.0 <= c.start_alt_ft <= 3000.0
    assert draw_cases(("B737",), 1, seed=4) != draw_cases(("B737",), 1, seed=5)


def test_a_small_run_reports_each_case(capsys) -> None:
    main(["--particles", "2000", "--per-noise", "1", "--types", "C550", "--duration", "60"])
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| C550 |")]
    assert len(rows) == 3 and all("longest" in r for r in rows)  # first seen in the air
    assert "filter, defaults: 3 climbs" in out and "segment posterior: 3 climbs" in out


def test_whole_adds_the_whole_climb_by_evidence_and_at_both_piece_errors(capsys) -> None:
    main(["--particles", "1000", "--per-noise", "1", "--types", "C550", "--duration", "250",
          "--whole"])
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| C550 |")]
    assert len(rows) == 3 and all("whole: 2 pieces, likeliest σ_piece" in r for r in rows)
    assert "whole climb, σ_piece from its evidence: 3 climbs" in out
    assert "whole climb, σ_piece 0.06: 3 climbs" in out and "whole climb, σ_piece 0.005: 3" in out
    header = next(line for line in out.splitlines() if line.startswith("| type |"))
    assert header.count("|") - 1 == rows[0].count("|") - 1  # one cell a column
