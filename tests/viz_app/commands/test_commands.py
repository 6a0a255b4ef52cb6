"""The command-line glue of ``viz-app estimate`` and ``viz-app simulate`` (viz_app.commands)."""

from __future__ import annotations

import argparse
import re

import pytest

from core.errors import ParameterError
from core.mass.settings import MassSettings
from core.mass.simulate import simulate_climb
from core.mass.window import SegmentWindow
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
    assert parse_segment(args.segment) == SegmentWindow(0.0, 60.0)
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


@pytest.mark.parametrize(("text", "window"), [
    ("1717243260,1717243380", SegmentWindow(1717243260.0, 1717243380.0)),
    ("+60,+180", SegmentWindow(60.0, 180.0, relative=True)),
    (" +0 , +30 ", SegmentWindow(0.0, 30.0, relative=True)),
    ("60,180", SegmentWindow(60.0, 180.0)),  # plain numbers are unix seconds, however small
])
def test_segment_forms_are_explicit(text: str, window: SegmentWindow) -> None:
    assert parse_segment(text) == window


@pytest.mark.parametrize(("text", "needle"), [
    ("+60,180", "expects T0,T1 in unix s, or +S0,+S1"),  # mixed forms
    ("60", "expects T0,T1"),
    ("+,+5", "expects T0,T1"),
    ("a,b", "expects T0,T1"),
    ("+180,+60", "end 60 must be after its start 180"),
    ("+nan,+5", "both ends must be numbers"),
])
def test_bad_segments_say_what_is_wrong(text: str, needle: str) -> None:
    with pytest.raises(ParameterError, match=re.escape(needle)):
        parse_segment(text)


def test_relative_and_absolute_segments_pick_the_same_seconds(tmp_path) -> None:
    from core import load_flight
    from core.mass import climb_segment

    path = tmp_path / "climb.csv"
    simulate_climb("B737", 60000.0, 0.96, duration_s=100).to_csv(path, index=False)
    flight = load_flight(path)
    first = float(flight.track(flight.aircraft[0])["timestamp"].min())
    rel = climb_segment(flight, flight.aircraft[0], parse_segment("+20,+50"))
    ab = climb_segment(flight, flight.aircraft[0],
                       parse_segment(f"{first + 20:.0f},{first + 50:.0f}"))
    assert (rel.t0, rel.t1) == (ab.t0, ab.t1) == (first + 20, first + 50)
