"""How well the mass filter does: simulated climbs with openap's physics and real flights.

Every case is run with each segment choice that applies ("takeoff": the first straight climb
after lift-off, take-off thrust and flaps; "longest": the longest straight climb above
1,500 ft; "whole": the whole climb in successive pieces, fuel burnt in between, one take-off
mass). Each row: error % of the mean against the truth (the recorded or simulated mass over
that segment; the mass at lift-off for "whole"), the reported ±2σ, whether it covers the
truth, and η. The real flights are every one in ``sample_flights/`` with a recorded mass.

    .venv/bin/python -m scripts.evaluate_mass [--particles 20000] [--thrust-error 0.10]
        [--only sim|real] [--real-seeds 1] [--liu-west-delta 0.8] [--csv out.csv]
        [--estimator filter|posterior]

Simulated cases (``SIM_CASES``): B737-700, A320 and Citation II, climbs held at 1,500–3,000
ft/min or at constant CAS, ISA and ISA+15 (with the ``temperature`` column), with and without
NACp/NACv, Σn2 noise; take-off cases from the runway with take-off thrust and 10° flaps, at
full thrust and at 80 % (a flex take-off); each type's climb-rate case again with η at the top
and the bottom of eq. 27's band (the filter's place on the m–η ridge follows the prior);
mismatch cases whose engines give 8 % more or less than openap's thrust; 15-minute climbs at
each type's CAS and 6-minute climbs at a held rate (the "whole" choice only). The filter's σ_T
for the simulated cases is ``SIM_THRUST_ERROR`` (their physics is openap's, which the tables
follow to 0.1 %), except the mismatch cases, which are run at the default σ_T.
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from core import Flight, load_flight
from core.mass import (
    EVIDENCE,
    THRUST_ERROR,
    MassSettings,
    NotApplicable,
    climb_posterior,
    estimate_mass,
    estimate_whole_climb,
    performance,
    prepare_mass_run,
    segment_posterior,
    simulate_climb,
)

ROOT = Path(__file__).resolve().parents[1]
SIM_THRUST_ERROR = 0.02
CHOICES = ("takeoff", "longest", "whole")


@dataclass(frozen=True)
class SimCase:
    name: str
    typecode: str
    mass_kg: float
    eta: float
    options: dict = field(default_factory=dict)
    choices: tuple[str, ...] = ("longest",)
    mismatch: bool = False  # run at the default σ_T: the simulator's engine is not openap's
    duration_s: int | None = None  # None: the evaluation's (130 s)


def _climb(alt_ft: float, tas_kt: float, **kw: object) -> dict:
    return {"start_alt_ft": alt_ft, "start_tas_kt": tas_kt, "fuel_burn": True, **kw}


def _takeoff(tas_kt: float, **kw: object) -> dict:
    return {"start_alt_ft": 0.0, "start_tas_kt": tas_kt, "hold": "speed", "takeoff": True,
            "flap_deg": 10.0, "fuel_burn": True, "duration_s": 60, **kw}


def _days() -> list[tuple[str, dict]]:
    """The four day and transponder variants of a climb: (name tag, ``simulate_climb`` options)."""
    return [(f"{'ISA+15' if dT else 'ISA'}, {'NAC' if nac else 'no NAC'}",
             {"dT_k": dT, "temperature_column": bool(dT), "nac": nac})
            for dT, nac in ((0.0, True), (15.0, False), (0.0, False), (15.0, True))]


SIM_CASES: list[SimCase] = []
for _type, _mass, _eta, _rate_case, _speed_case, _to_tas in (
        ("B737", 60000.0, 0.96, (6000.0, 250.0, 1500.0), (7000.0, 290.0), 160.0),
        ("A320", 66000.0, 0.97, (8000.0, 280.0, 3000.0), (10000.0, 300.0), 160.0),
        ("C550", 6000.0, 0.98, (6000.0, 200.0, 2000.0), (8000.0, 220.0), 120.0)):
    for tag, day in _days():
        a, v, r = _rate_case
        SIM_CASES.append(SimCase(f"{_type} {r:.0f} ft/min, {tag}", _type, _mass, _eta,
                                 _climb(a, v, climb_rate_fpm=r, **day)))
        a, v = _speed_case
        SIM_CASES.append(SimCase(f"{_type} {v:.0f} kt CAS hold, {tag}", _type, _mass, _eta,
                                 _climb(a, v, hold="speed", **day)))
    SIM_CASES.append(SimCase(f"{_type} take-off, ISA, NAC", _type, _mass, _eta,
                             _takeoff(_to_tas), choices=("takeoff",)))
    SIM_CASES.append(SimCase(f"{_type} take-off, ISA+15, no NAC", _type, _mass, _eta,
                             _takeoff(_to_tas, dT_k=15.0, temperature_column=True, nac=False),
                             choices=("takeoff",)))
    SIM_CASES.append(SimCase(f"{_type} take-off at 80 % thrust (flex), ISA, NAC", _type, _mass,
                             0.80, _takeoff(_to_tas), choices=("takeoff",)))
    # the same climb with η at the top and the bottom of eq. 27's band at this mass
    _low = round(float(1.0 - 0.2 * (performance(_type).mtow_kg - _mass)
                       / (performance(_type).mtow_kg - performance(_type).oew_kg)) + 0.005, 3)
    a, v, r = _rate_case
    for _edge in (1.0, _low):
        SIM_CASES.append(SimCase(f"{_type} {r:.0f} ft/min at η {_edge:.3f} (eq. 27's "
                                 f"{'top' if _edge == 1.0 else 'bottom'})", _type, _mass, _edge,
                                 _climb(a, v, climb_rate_fpm=r)))
SIM_CASES.append(SimCase("B737 2500 ft/min, engines +8 % over openap", "B737", 60000.0, 0.95,
                         _climb(7000.0, 280.0, climb_rate_fpm=2500.0, thrust_factor=1.08),
                         mismatch=True))
SIM_CASES.append(SimCase("A320 CAS hold, engines −8 % under openap", "A320", 66000.0, 0.99,
                         _climb(9000.0, 290.0, hold="speed", thrust_factor=0.92),
                         mismatch=True))

# whole climbs: 15 minutes at each type's CAS from its CAS-hold case (climb thrust, the rate
# what it gives: 1,850–2,400 ft/min in the first minute, 740–930 in the last), in pieces
for _type, _mass, _eta, _alt, _cas in (("B737", 60000.0, 0.96, 7000.0, 290.0),
                                       ("A320", 66000.0, 0.97, 10000.0, 300.0),
                                       ("C550", 6000.0, 0.98, 8000.0, 220.0)):
    for tag, day in _days():
        SIM_CASES.append(SimCase(
            f"{_type} {_cas:.0f} kt CAS climb, 15 min, {tag}", _type, _mass, _eta,
            _climb(_alt, _cas, hold="speed", **day), choices=("whole",), duration_s=900))
# and 6 minutes at a held climb rate (the speed what the thrust gives: 200 → 230, 250 → 300 and
# 250 → 370 kt TAS; a higher rate is not held for minutes at these masses)
for _type, _mass, _eta, _alt, _tas, _rate in (("B737", 60000.0, 0.96, 6000.0, 250.0, 1500.0),
                                              ("A320", 66000.0, 0.97, 4000.0, 250.0, 2000.0),
                                              ("C550", 6000.0, 0.98, 6000.0, 200.0, 2000.0)):
    for tag, day in _days():
        SIM_CASES.append(SimCase(
            f"{_type} {_rate:.0f} ft/min for 6 min, {tag}", _type, _mass, _eta,
            _climb(_alt, _tas, climb_rate_fpm=_rate, **day), choices=("whole",),
            duration_s=360))
SIM_PIECE_THRUST_ERROR = 0.005  # σ_piece of the whole climb's posterior on these simulations

REAL_FLIGHTS = {
    "A320 fuelflow (traffic)": ROOT / "sample_flights" / "climb_fuelflow_a320.csv",
    "A320 QAR (openap)": ROOT / "sample_flights" / "climb_qar_a320.csv",
}


@dataclass(frozen=True)
class Row:
    case: str
    choice: str
    truth_kg: float
    mass_kg: float
    std_kg: float
    eta: float
    segment: str  # altitudes or pieces
    seconds: float

    @property
    def error_pct(self) -> float:
        return 100.0 * (self.mass_kg / self.truth_kg - 1.0)

    @property
    def covered(self) -> bool:
        return abs(self.mass_kg - self.truth_kg) <= 2.0 * self.std_kg


def simulate_case(case: SimCase, seed: int = 1, duration_s: int = 130) -> Flight:
    """The case's flight (written to a temporary CSV and loaded as a user would), over the
    case's own duration where it has one."""
    opts = {"duration_s": case.duration_s or duration_s, **case.options}
    frame = simulate_climb(case.typecode, case.mass_kg, case.eta, noise="n2", seed=seed,
                           **opts)
    path = Path(tempfile.mkdtemp(prefix="evaluate_mass_")) / "case.csv"
    frame.to_csv(path, index=False)
    return load_flight(path)


def run(name: str, flight: Flight, choice: str, particles: int, seed: int,
        thrust_error: float, takeoff_eta_floor: float | None = None,
        estimator: str = "filter", piece_thrust_error: float | None = None,
        **changes: object) -> Row | None:
    """One estimate; None when the choice does not apply to the flight. ``changes``: other
    ``MassSettings`` fields (e.g. ``liu_west_delta``). ``estimator`` "posterior": the segment
    posterior (``core.mass.segment_posterior``) instead of the particle filter; for "whole",
    the whole climb's (``core.mass.climb_posterior``, with ``piece_thrust_error``; None: from
    the climb's evidence)."""
    start = time.perf_counter()
    try:
        if estimator == "posterior":
            if choice == "whole":
                c = climb_posterior(flight, particles=particles, thrust_error=thrust_error,
                                    piece_thrust_error=piece_thrust_error, **changes)
                if c.truth_mass_kg is None:
                    return None
                return Row(name, choice, c.truth_mass_kg, c.mass_kg, c.mass_std_kg, c.eta,
                           f"{len(c.pieces)} pieces", time.perf_counter() - start)
            prepared = prepare_mass_run(flight, particles=particles, seed=seed,
                                        thrust_error=thrust_error, segment_choice=choice,
                                        takeoff_eta_floor=takeoff_eta_floor, **changes)
            seg = prepared.segment
            if seg.truth_mass_kg is None:
                return None
            post = segment_posterior(seg.observations, prepared.params)
            return Row(name, choice, seg.truth_mass_kg, post.mass_kg, post.mass_std_kg,
                       post.eta_mean, f"{seg.t1 - seg.t0:.0f} s", time.perf_counter() - start)
        if choice == "whole":
            w = estimate_whole_climb(flight, particles=particles, seed=seed,
                                     thrust_error=thrust_error,
                                     takeoff_eta_floor=takeoff_eta_floor, **changes)
            if w.truth_mass_kg is None:
                return None
            return Row(name, choice, w.truth_mass_kg, w.mass_kg, w.mass_std_kg, w.eta,
                       f"{len(w.pieces)} pieces", time.perf_counter() - start)
        e = estimate_mass(flight, particles=particles, seed=seed, thrust_error=thrust_error,
                          segment_choice=choice, takeoff_eta_floor=takeoff_eta_floor,
                          **changes)
    except NotApplicable:
        return None
    if e.truth_mass_kg is None:
        return None
    return Row(name, choice, e.truth_mass_kg, e.mass_kg, e.mass_std_kg, e.eta,
               f"{e.segment[1] - e.segment[0]:.0f} s", time.perf_counter() - start)


def evaluate_sim(cases: list[SimCase], particles: int, seed: int, thrust_error: float,
                 duration_s: int = 130, takeoff_eta_floor: float | None = None,
                 estimator: str = "filter", **changes: object) -> list[Row]:
    rows = []
    for case in cases:
        flight = simulate_case(case, duration_s=duration_s)
        te = thrust_error if case.mismatch else SIM_THRUST_ERROR
        for choice in case.choices:
            row = run(case.name, flight, choice, particles, seed, te, takeoff_eta_floor,
                      estimator, SIM_PIECE_THRUST_ERROR, **changes)
            if row is not None:
                rows.append(row)
                print(_line(row), file=sys.stderr, flush=True)
    return rows


def evaluate_real(particles: int, seed: int, thrust_error: float, seeds: int = 1,
                  takeoff_eta_floor: float | None = None,
                  choices: list[str] | None = None, estimator: str = "filter",
                  piece_thrust_error: float | None = None,
                  **changes: object) -> list[Row]:
    """Every recorded flight, every choice (or ``choices``); ``seeds`` filter seeds from
    ``seed`` on (one for "whole", which runs a filter per piece)."""
    rows = []
    for name, path in REAL_FLIGHTS.items():
        flight = load_flight(path)
        for choice in choices or CHOICES:
            for s in range(seed, seed + (1 if choice == "whole" else seeds)):
                label = name if seeds == 1 else f"{name}, seed {s}"
                row = run(label, flight, choice, particles, s, thrust_error,
                          takeoff_eta_floor, estimator, piece_thrust_error, **changes)
                if row is not None:
                    rows.append(row)
                    print(_line(row), file=sys.stderr, flush=True)
    return rows


def _line(r: Row) -> str:
    return (f"{r.case:44s} {r.choice:8s} {r.mass_kg:9,.0f} ± {2 * r.std_kg:7,.0f} truth "
            f"{r.truth_kg:9,.0f} {r.error_pct:+6.1f} % {'yes' if r.covered else 'NO ':3s} "
            f"η {r.eta:.3f} ({r.segment}, {r.seconds:.1f} s)")


def markdown(rows: list[Row]) -> str:
    out = ["| case | segment | estimate | ±2σ | truth | error | covered | η |",
           "|---|---|---:|---:|---:|---:|---|---:|"]
    for r in rows:
        out.append(f"| {r.case} | {r.choice} ({r.segment}) | {r.mass_kg:,.0f} kg | "
                   f"{2 * r.std_kg:,.0f} kg | {r.truth_kg:,.0f} kg | {r.error_pct:+.1f} % | "
                   f"{'yes' if r.covered else '**no**'} | {r.eta:.3f} |")
    return "\n".join(out)


def summary(rows: list[Row]) -> str:
    lines = []
    for choice in CHOICES:
        sel = [r for r in rows if r.choice == choice]
        if sel:
            mae = np.mean([abs(r.error_pct) for r in sel])
            cov = sum(r.covered for r in sel)
            lines.append(f"- {choice}: {len(sel)} runs, mean |error| {mae:.1f} %, ±2σ covers "
                         f"{cov} of {len(sel)}")
    return "\n".join(lines)


def main() -> None:
    from viz_app.commands.mass import piece_error  # the command's own parsing of the option

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--thrust-error", type=float, default=THRUST_ERROR)
    ap.add_argument("--only", choices=("sim", "real"))
    ap.add_argument("--real-seeds", type=int, default=1,
                    help="filter seeds per recorded flight and choice (from --seed on; one for "
                         "whole)")
    ap.add_argument("--takeoff-eta-floor", type=float,
                    help="η_TO of the reduced-thrust take-off prior (e.g. 0.75; default: eq. 27)")
    ap.add_argument("--liu-west-delta", type=float, default=MassSettings().liu_west_delta,
                    help="δ of the Liu–West kernel (default %(default)s)")
    ap.add_argument("--cases", help="only the simulated cases whose name contains this")
    ap.add_argument("--choices", help="only these segment choices, comma-separated")
    ap.add_argument("--estimator", choices=("filter", "posterior"), default="filter",
                    help="posterior: the segment posterior without a kernel "
                         "(core.mass.segment_posterior; for whole, core.mass.climb_posterior; "
                         "deterministic, one seed)")
    ap.add_argument("--piece-thrust-error", type=piece_error, default=EVIDENCE,
                    help="σ_piece of the whole climb's posterior on the recorded flights "
                         "(default: from each climb's evidence, as viz-app; simulations: "
                         f"{SIM_PIECE_THRUST_ERROR:g})")
    ap.add_argument("--csv", type=Path)
    args = ap.parse_args()
    if args.estimator == "posterior":
        args.real_seeds = 1
    rows: list[Row] = []
    if args.only != "real":
        cases = [c for c in SIM_CASES if args.cases is None or args.cases in c.name]
        rows += evaluate_sim(cases, args.particles, args.seed, args.thrust_error,
                             takeoff_eta_floor=args.takeoff_eta_floor,
                             estimator=args.estimator, liu_west_delta=args.liu_west_delta)
    if args.only != "sim":
        rows += evaluate_real(args.particles, args.seed, args.thrust_error,
                              args.real_seeds, args.takeoff_eta_floor,
                              None if args.choices is None else args.choices.split(","),
                              estimator=args.estimator,
                              piece_thrust_error=(None if args.piece_thrust_error == EVIDENCE
                                                  else args.piece_thrust_error),
                              liu_west_delta=args.liu_west_delta)
    what = ("segment posterior (no kernel)" if args.estimator == "posterior"
            else f"{args.particles} particles, seed {args.seed}, "
                 f"Liu–West δ {args.liu_west_delta:g}")
    print(f"{what}, σ_T {args.thrust_error:g} (real, "
          f"mismatch), {SIM_THRUST_ERROR:g} (openap-physics simulations), take-off prior "
          f"{'eq. 27' if args.takeoff_eta_floor is None else args.takeoff_eta_floor}\n")
    print(markdown(rows))
    print()
    print(summary(rows))
    if args.csv:
        with args.csv.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=[*asdict(rows[0]), "error_pct", "covered"])
            writer.writeheader()
            for r in rows:
                writer.writerow({**asdict(r), "error_pct": r.error_pct, "covered": r.covered})


if __name__ == "__main__":
    main()
