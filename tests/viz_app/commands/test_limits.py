"""Every numeric option is range-checked where it is parsed (core.limits), with one line.

The cases are the ones that ended in a traceback, in memory exhaustion or in a wrong answer
before: each must exit 2 with a single ``viz-app: error:`` line naming the option.
"""

from __future__ import annotations

import json
import math

import pytest

import core.limits as limits
from core.errors import ParameterError
from core.limits import LIMITS, check_particles
from core.wind.estimate import WindSettings, estimate_wind
from core.wind.own_track import ground_station
from tests.conftest import SAMPLES
from viz_app.cli import main

CLIMB = str(SAMPLES / "climb_BAW3AK_LFBO.csv")


@pytest.mark.parametrize(("args", "needle"), [
    (["estimate", "--flight", CLIMB, "--seed", "-1"], "--seed: -1: out of range"),
    (["estimate", "--flight", CLIMB, "--bin-ft", "0.001"], "--bin-ft: 0.001: out of range"),
    (["estimate", "--flight", CLIMB, "--top-ft", "1e9"], "--top-ft: 1e+09: out of range"),
    (["estimate", "--flight", CLIMB, "--bin-ft", "50", "--top-ft", "60000"],
     "1201 altitude bins; at most 100"),
    (["estimate", "--flight", CLIMB, "--particles", "1e9"], "--particles: 1e+09: out of range"),
    (["estimate", "--flight", CLIMB, "--particles", "2.5"], "not a whole number"),
    (["estimate", "--flight", CLIMB, "--segment", "0,inf"], "both ends must be numbers"),
    (["estimate", "--flight", CLIMB, "--segment=-5,10"], "--segment -5: out of range"),
    (["estimate", "--flight", CLIMB, "--max-distance-nm", "-3"], "--max-distance-nm: -3"),
    (["estimate", "--flight", CLIMB, "--nominal", "500,1000,270"], "--nominal V0 500: out of"),
    (["estimate", "--flight", CLIMB, "--alpha", "0", "--q", "0", "--r-alt", "0"],
     "--r-alt: 0: out of range (R_alt, eq. 10 must be above 0"),
    (["simulate", "--duration", "1e9", "--out", "x.csv"], "--duration: 1e+09: out of range"),
    (["simulate", "--mass", "nan", "--out", "x.csv"], "--mass: nan: not a number"),
    (["--flight", CLIMB, "--particles", "0"], "--particles: 0: out of range"),
    (["--flight", CLIMB, "--port", "-1"], "--port: -1: out of range"),
])
def test_out_of_range_options_answer_one_line(args, needle, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("viz-app: error:"), err
    assert needle in err, err


def test_particles_above_free_memory_are_refused_with_what_fits(monkeypatch):
    monkeypatch.setattr(limits, "available_memory_bytes", lambda: 1 << 30)
    fits = (1 << 30) // 2 // limits.BYTES_PER_PARTICLE
    with pytest.raises(ParameterError, match=f"at most {fits:,} particles would"):
        check_particles(5_000_000)
    assert check_particles(fits) == fits


def test_zero_noise_settings_are_refused_in_the_core_with_the_reason(schiphol_flight):
    # R_alt > 0 keeps S = C P Cᵀ + R positive definite (core.limits): refused when made
    with pytest.raises(ValueError, match="r_alt 0: out of range"):
        estimate_wind(schiphol_flight, WindSettings(alpha=0.0, q=0.0, r_alt=0.0),
                      ground_station(schiphol_flight))
    # the smallest R_alt allowed keeps every number finite
    est = estimate_wind(schiphol_flight, WindSettings(alpha=0.0, q=0.0, r_alt=1e-6),
                        ground_station(schiphol_flight))
    text = json.dumps(est.to_json(600.0), allow_nan=False)  # raises on NaN or Infinity
    assert "NaN" not in text


def test_every_limit_refuses_its_edges_and_accepts_inside():
    for lim in LIMITS.values():
        assert lim.problem(math.nan) and lim.problem(math.inf)
        assert lim.problem(lim.hi * 1.5 + 1) is not None
        assert lim.problem(lim.lo - 1) is not None
        mid = (lim.lo + lim.hi) / 2
        assert lim.problem(round(mid) if lim.integer else mid) is None


def test_memory_exhaustion_ends_in_one_line_not_a_traceback(monkeypatch, capsys):
    # the last guard behind the readers' budget: whatever stage runs out of memory
    import core

    def exhausted(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(core, "load_flight", exhausted)
    assert main(["estimate", "--flight", CLIMB]) == 3
    err = capsys.readouterr().err.strip()
    assert err.startswith("viz-app: error: out of memory") and "\n" not in err


def test_the_piece_thrust_error_is_evidence_or_a_number_in_range() -> None:
    """``--piece-thrust-error``: ``evidence`` (the default, any case) or a σ in its range."""
    import argparse

    from core.mass import EVIDENCE
    from viz_app.commands.mass import piece_error

    assert piece_error("evidence") == piece_error(" Evidence ") == EVIDENCE
    assert piece_error("0.08") == 0.08
    for bad in ("-1", "0.6", "often"):
        with pytest.raises(argparse.ArgumentTypeError):
            piece_error(bad)
