"""Command-line glue for ``viz-app estimate`` (the ``"mass"`` key) and ``viz-app simulate``.

``viz_app/cli.py`` wires these into ``viz-app``. Bad parameters raise
:class:`core.errors.ParameterError` (one line for the user).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from core.errors import ParameterError
from core.flight import Flight
from core.limits import LIMITS, check_particles
from core.mass.estimate import estimate_mass
from core.mass.filter import KERNELS
from core.mass.noise import NOISE_MODELS
from core.mass.segment import NotApplicable, WindProfile
from core.output_file import open_output
from core.progress import ProgressBar
from core.resampling import RESAMPLERS

NOISE_CHOICES = ("auto", *NOISE_MODELS)
# hook for the terminal-area scenario: name -> function(args) -> int, filled in by its module
SCENARIOS: dict[str, object] = {}


def parse_segment(text: str | None) -> tuple[float, float] | None:
    """``"T0,T1"`` (seconds) -> (t0, t1); ParameterError when it does not parse."""
    if text is None:
        return None
    parts = str(text).split(",")
    try:
        t0, t1 = (float(p) for p in parts)
    except ValueError:
        raise ParameterError(f"--segment expects T0,T1 in seconds, got '{text}'") from None
    t0, t1 = (LIMITS["segment"].check(t, "--segment") for t in (t0, t1))
    if not t1 > t0:
        raise ParameterError(f"--segment end {t1:g} must be after its start {t0:g}")
    return t0, t1


def add_estimate_arguments(parser: argparse.ArgumentParser) -> None:
    """The mass filter's options of ``viz-app estimate``."""
    g = parser.add_argument_group("mass and thrust (particle filter)")
    g.add_argument("--target", metavar="ICAO24", help="aircraft to estimate (default: the "
                   "one with the longest straight climb)")
    g.add_argument("--aircraft", metavar="TYPE", help="ICAO type designator (default: the "
                   "flight's typecode), e.g. B737, A320, C550")
    g.add_argument("--particles", type=LIMITS["particles"], default=100_000, metavar="N")
    g.add_argument("--noise-model", default="auto", choices=NOISE_CHOICES)
    g.add_argument("--resampling", default="residual", choices=tuple(RESAMPLERS))
    g.add_argument("--seed", type=LIMITS["seed"], default=0, metavar="S")
    g.add_argument("--kernel", default="liu-west", choices=KERNELS,
                   help="kernel on m and η: liu-west (default; shrinks toward the mean so "
                   "the reported σ is honest) or paper (eq. 40 random walk)")
    g.add_argument("--segment", metavar="T0,T1", help="climb segment, unix s or s since the "
                   "aircraft's first report")


def run_estimate(args: argparse.Namespace, flight: Flight,
                 wind_profile: WindProfile | None = None) -> tuple[dict | None, list[str]]:
    """The ``"mass"`` JSON dict (or None when it does not apply) and summary lines."""
    check_particles(args.particles)
    LIMITS["seed"].check(args.seed)
    try:
        est = estimate_mass(
            flight, target=args.target, aircraft=args.aircraft, particles=args.particles,
            noise_model=args.noise_model, resampling=args.resampling, seed=args.seed,
            segment=parse_segment(args.segment), wind_profile=wind_profile,
            progress=ProgressBar(1, "mass filter"), kernel=getattr(args, "kernel", "liu-west"))
    except NotApplicable as why:
        return None, [f"mass: not estimated: {why}"]
    return est.to_json(), est.summary_lines()


def add_simulate_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``viz-app simulate``."""
    parser.add_argument("--aircraft", default="B737", metavar="TYPE")
    parser.add_argument("--mass", type=LIMITS["mass"], default=60000.0, metavar="KG")
    parser.add_argument("--eta", type=LIMITS["eta"], default=0.96, metavar="ETA")
    parser.add_argument("--noise", default="n2", choices=tuple(NOISE_MODELS))
    parser.add_argument("--seed", type=LIMITS["seed"], default=0, metavar="S")
    parser.add_argument("--duration", type=LIMITS["duration"], default=120, metavar="S",
                        help="seconds of climb")
    parser.add_argument("--scenario", default="climb", help="climb (default) or a registered "
                        "scenario such as tma")
    parser.add_argument("--out", required=True, metavar="F.csv")


def run_simulate(args: argparse.Namespace) -> int:
    """Write the simulated flight; returns the exit status."""
    scenario = getattr(args, "scenario", "climb")
    if scenario != "climb":
        import core.scenario_tma  # noqa: F401  (registers "tma" in SCENARIOS)

        if scenario not in SCENARIOS:
            raise ParameterError(f"unknown scenario '{scenario}'; known: climb"
                                 + "".join(f", {s}" for s in SCENARIOS))
        return int(SCENARIOS[scenario](args))  # type: ignore[operator]
    from core.mass.simulate import simulate_climb

    frame = simulate_climb(args.aircraft, args.mass, args.eta, noise=args.noise,
                           seed=args.seed, duration_s=args.duration)
    out = Path(args.out)
    with open_output(out, "--out", newline="") as f:
        frame.to_csv(f, index=False)
    print(f"{out}: {len(frame)} s of {frame['typecode'].iloc[0]} climb, mass {args.mass:g} kg, "
          f"η {args.eta:g}, noise {args.noise}, seed {args.seed}")
    return 0
