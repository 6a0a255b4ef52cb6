"""The command-line glue of ``viz-app estimate`` and ``viz-app simulate`` (viz_app.commands)."""

from __future__ import annotations

import argparse

import pytest

from core.errors import ParameterError
from core.mass.settings import MassSettings
from core.mass.simulate import simulate_climb
from viz_app.commands.mass import add_estimate_arguments, parse_segment, run_estimate
from viz_app.commands.simulate import SCENARIOS, run_simulate


def _estimate_args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_estimate_arguments(parser)
    return parser.parse_args(list(argv))


def test_estimate_options_default_to_the_mass_settings() -> None:
    args = _estimate_args("--particles", "500", "--segment", "0,60")
    d = MassSettings()
    assert (args.noise_model, args.resampling, args.seed, args.kernel) == (
        d.noise_model, d.resampling, d.seed, d.kernel)
    assert _estimate_args().particles == d.particles
    assert parse_segment(args.segment) == (0.0, 60.0)
    with pytest.raises(ParameterError):
        parse_segment("60,0")


def test_level_flight_is_reported_not_estimated(tmp_path) -> None:
    from core.flight import load_flight

    path = tmp_path / "level.csv"
    simulate_climb("A320", 65000.0, 0.98, climb_rate_fpm=0.0, duration_s=90).to_csv(
        path, index=False)
    result, lines = run_estimate(_estimate_args("--particles", "1000"), load_flight(path))
    assert result is None and "not estimated" in lines[0]


def test_scenarios_are_a_plain_table() -> None:
    assert set(SCENARIOS) == {"climb", "tma"}
    args = argparse.Namespace(scenario="nope", out="x.csv")
    with pytest.raises(ParameterError, match="unknown scenario 'nope'; known: climb, tma"):
        run_simulate(args)
