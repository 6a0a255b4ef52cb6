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


def test_from_prior_draws_the_whole_prior_with_the_thrust_error() -> None:
    """Masses over all of OEW–MTOW, the setting in eq. 27's band, τ ~ N(1, σ_T²) cut at the
    prior's ±2.5 σ_T; the default draws keep τ = 1."""
    cases = draw_cases(("B737", "A320", "C550"), 40, seed=3, from_prior=True)
    tau = np.array([c.thrust_factor for c in cases])
    assert abs(tau.mean() - 1.0) < 0.03 and 0.08 < tau.std() < 0.12
    assert tau.min() >= 0.75 and tau.max() <= 1.25
    for typecode in ("B737", "A320", "C550"):
        perf = performance(typecode)
        x = np.array([(c.mass_kg - perf.oew_kg) / (perf.mtow_kg - perf.oew_kg)
                      for c in cases if c.typecode == typecode])
        assert x.min() < 0.1 and x.max() > 0.9 and np.all((x >= 0) & (x <= 1))
    for c in cases:
        assert float(eta_min(np.float64(c.mass_kg), c_perf := performance(c.typecode))) \
            <= c.eta <= 1.0, c_perf.typecode
    assert all(c.thrust_factor == 1.0 for c in draw_cases(("B737",), 3, seed=3))


def test_from_prior_flies_the_thrust_factor(capsys) -> None:
    main(["--particles", "1000", "--per-noise", "1", "--types", "C550", "--duration", "150",
          "--from-prior", "--seed", "2"])
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| C550 |")]
    taus = [float(r.split("|")[5]) for r in rows]
    assert len(rows) == 3 and any(abs(t - 1.0) > 0.01 for t in taus)
    assert all("longest" in r for r in rows)
    assert "segment posterior: 3 climbs" in out and "±1σ" in out and "mean error" in out


def test_a_climb_too_short_to_cut_is_listed_not_counted(capsys) -> None:
    main(["--particles", "1000", "--per-noise", "1", "--types", "C550", "--duration", "60",
          "--from-prior", "--seed", "2"])
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| C550 |")]
    assert len(rows) == 3 and all("not counted: " in r and "no straight climb" in r
                                  for r in rows)
    assert "segment posterior: no climb counted" in out
