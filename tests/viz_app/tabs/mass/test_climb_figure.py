"""The whole climb's ridges figure: one line per piece, the posterior's ±2σ, the truth, and a
subtitle that says what σ_piece the combination took (given, from the ridges' spread, or not
told by it)."""

from __future__ import annotations

import dataclasses

import pytest

from core.mass import climb_posterior
from core.mass.climb_posterior import PIECE_ERROR_GRID
from scripts.evaluate_mass import SimCase, _climb, simulate_case
from viz_app.tabs.mass.climb import ridges_figure


@pytest.fixture(scope="module")
def climb():
    case = SimCase("C550 220 kt CAS hold", "C550", 6000.0, 0.98, _climb(8000.0, 220.0,
                                                                        hold="speed"))
    return climb_posterior(simulate_case(case, duration_s=370), thrust_error=0.02, masses=30)


def _subtitle(fig) -> str:
    return fig.layout.title.text.split("<sub>")[1]


def test_each_piece_its_line_and_the_evidence_in_the_subtitle(climb) -> None:
    fig = ridges_figure(climb)
    assert len(climb.pieces) == 3
    assert len(fig.data) == len(climb.pieces) + 2  # the ridges, the ±2σ, the truth
    assert climb.piece_error_told
    assert f"σ_piece ≈ {climb.likeliest_piece_error:g} from the ridges' spread" in _subtitle(fig)


def test_the_subtitle_says_when_the_spread_does_not_tell_or_sigma_was_given(climb) -> None:
    flat = dataclasses.replace(climb, piece_error_weights=dict.fromkeys(PIECE_ERROR_GRID, 1 / 8))
    assert "does not tell" in _subtitle(ridges_figure(flat))
    given = dataclasses.replace(climb, piece_thrust_error=0.02)
    assert "; σ_piece 0.02</sub>" in ridges_figure(given).layout.title.text
