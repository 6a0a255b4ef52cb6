"""``viz-app simulate``: write a simulated flight with a known answer.

Scenarios: ``climb`` (one straight climb, ``core.mass.simulate``) and ``tma`` (a terminal-area
hour with its wind truth beside it, ``core.scenario_tma``).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from core import LIMITS, TARGET_CALLSIGN, TARGET_ICAO24, ParameterError, open_output, write_tma
from core.mass import NOISE_MODELS, simulate_climb
from core.wind import truth_path


def add_simulate_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``viz-app simulate``."""
    parser.add_argument("--aircraft", default="B737", metavar="TYPE",
                        help="ICAO type designator openap knows (default %(default)s)")
    parser.add_argument("--mass", type=LIMITS["mass"], default=60000.0, metavar="KG",
                        help="the true mass, kg (default %(default)g)")
    parser.add_argument("--eta", type=LIMITS["eta"], default=0.96, metavar="ETA",
                        help="the true thrust setting η (default %(default)g)")
    parser.add_argument("--noise", default="n2", choices=tuple(NOISE_MODELS),
                        help="ADS-B noise model of eq. 28 (default %(default)s)")
    parser.add_argument("--seed", type=LIMITS["seed"], default=0, metavar="S",
                        help="random seed of the noise (default %(default)s)")
    parser.add_argument("--duration", type=LIMITS["duration"], default=120, metavar="S",
                        help="seconds of climb (default %(default)s)")
    parser.add_argument("--scenario", default="climb",
                        help="climb (default) or tma (a terminal-area hour)")
    parser.add_argument("--out", required=True, metavar="F.csv",
                        help="the CSV to write (with its truth columns mass and "
                        "thrust_setting)")


def simulate_one_climb(args: argparse.Namespace) -> int:
    """``--scenario climb``: one straight climb of ``--duration`` seconds."""
    frame = simulate_climb(args.aircraft, args.mass, args.eta, noise=args.noise,
                           seed=args.seed, duration_s=args.duration)
    out = Path(args.out)
    with open_output(out, "--out", newline="") as f:
        frame.to_csv(f, index=False)
    print(f"{out}: {len(frame)} s of {frame['typecode'].iloc[0]} climb, mass {args.mass:g} kg, "
          f"η {args.eta:g}, noise {args.noise}, seed {args.seed}")
    return 0


def simulate_terminal_area(args: argparse.Namespace) -> int:
    """``--scenario tma``: --seed, --out; --aircraft/--mass/--eta/--noise set the target
    departure; --duration (a climb's length) does not apply: the scenario is an hour.
    """
    out = Path(args.out)
    frame, _ = write_tma(out, seed=args.seed, target_type=args.aircraft, mass_kg=args.mass,
                         eta=args.eta, noise=args.noise)
    print(f"{out}: terminal-area hour, {len(frame)} reports of {frame['icao24'].nunique()} "
          f"aircraft, target {TARGET_ICAO24} ({TARGET_CALLSIGN}) {args.aircraft} "
          f"{args.mass:g} kg η {args.eta:g}; truth wind profile in {truth_path(out)}")
    return 0


SCENARIOS: dict[str, Callable[[argparse.Namespace], int]] = {
    "climb": simulate_one_climb,
    "tma": simulate_terminal_area,
}


def run_simulate(args: argparse.Namespace) -> int:
    """Write the simulated flight of ``--scenario``; returns the exit status."""
    run = SCENARIOS.get(args.scenario)
    if run is None:
        raise ParameterError(f"unknown scenario '{args.scenario}'; known: "
                             + ", ".join(SCENARIOS))
    return run(args)
