"""The mass answer on climbs first seen in the air, η anywhere in eq. 27's band.

Simulated with openap's physics (``simulate_climb``): B737, A320 and C550, first seen 1,500–
3,000 ft up with the speed held and the climb rate free, ISA+15 with the temperature column,
noise Σn1–Σn3, masses drawn from the upper three quarters of OEW–MTOW and η from its whole band
(seeded). Each is estimated with the command's defaults (``MassSettings``: one million
particles, σ_T 0.10, the automatic segment, which is the longest climb: there is no lift-off)
and with the segment posterior of the same segment (``segment_posterior``). Each row: error of
the mean against the truth, ±2σ, covered or not, η, and where the true η sits in its band
(0 its bottom, 1 its top).

``--wing-area C550=30.0`` flies that type with another wing area (``simulate_climb``'s
``wing_area_m2``) while the filter keeps openap's: the Model 550 Citation II's 30.0 m² against
openap's C550, which is the S550's 31.83 m².

    .venv/bin/python -m scripts.evaluate_in_air [--particles 1000000] [--per-noise 2]
        [--wing-area C550=30.0] [--types B737,A320,C550]
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core import load_flight
from core.mass import (
    THRUST_ERROR,
    eta_min,
    performance,
    prepare_mass_run,
    run_prepared,
    segment_posterior,
    simulate_climb,
)

TYPES = ("B737", "A320", "C550")
START_TAS_KT = {"B737": 230.0, "A320": 220.0, "C550": 170.0}
NOISES = ("n1", "n2", "n3")


@dataclass(frozen=True)
class Case:
    typecode: str
    noise: str
    mass_kg: float
    eta: float
    band: float  # where η sits in [η_min(m), 1]
    start_alt_ft: float
    seed: int


@dataclass(frozen=True)
class Answer:
    error_pct: float
    two_sigma_pct: float
    covered: bool
    eta: float


def draw_cases(types: tuple[str, ...], per_noise: int, seed: int) -> list[Case]:
    """``per_noise`` cases per type and noise model, from one seeded generator."""
    rng = np.random.default_rng(seed)
    cases = []
    for typecode in types:
        perf = performance(typecode)
        span = perf.mtow_kg - perf.oew_kg
        for noise in NOISES:
            for _ in range(per_noise):
                mass = float(rng.uniform(perf.oew_kg + 0.25 * span, perf.mtow_kg - 0.03 * span))
                low = float(eta_min(np.float64(mass), perf))
                eta = float(rng.uniform(low + 0.003, 1.0))
                cases.append(Case(typecode, noise, mass, eta, (eta - low) / (1.0 - low),
                                  float(rng.uniform(1500.0, 3000.0)), int(rng.integers(10_000))))
    return cases


def _answer(mass: float, std: float, eta: float, truth: float) -> Answer:
    return Answer(100.0 * (mass / truth - 1.0), 200.0 * std / truth,
                  abs(mass - truth) <= 2.0 * std, eta)


def evaluate(case: Case, particles: int, duration_s: int, wing_area_m2: float | None
             ) -> tuple[str, Answer, Answer]:
    """(segment, the filter's answer, the segment posterior's) for one case."""
    frame = simulate_climb(case.typecode, case.mass_kg, case.eta, noise=case.noise,
                           seed=case.seed, duration_s=duration_s,
                           start_alt_ft=case.start_alt_ft,
                           start_tas_kt=START_TAS_KT.get(case.typecode, 200.0), hold="speed",
                           dT_k=15.0, temperature_column=True, wing_area_m2=wing_area_m2)
    path = Path(tempfile.mkdtemp(prefix="evaluate_in_air_")) / "climb.csv"
    frame.to_csv(path, index=False)
    run = prepare_mass_run(load_flight(path), particles=particles, thrust_error=THRUST_ERROR)
    truth = run.segment.truth_mass_kg
    assert truth is not None
    est = run_prepared(run)
    post = segment_posterior(run.segment.observations, run.params)
    label = f"{run.segment_choice} ({run.segment.t1 - run.segment.t0:.0f} s)"
    return (label, _answer(est.mass_kg, est.mass_std_kg, est.eta, truth),
            _answer(post.mass_kg, post.mass_std_kg, post.eta_mean, truth))


def _cell(a: Answer) -> str:
    return f"{a.error_pct:+.1f} % ± {a.two_sigma_pct:.1f} %{'' if a.covered else ' **no**'}"


def summary(name: str, answers: list[Answer]) -> str:
    err = np.abs([a.error_pct for a in answers])
    return (f"{name}: {len(answers)} climbs, mean |error| {err.mean():.1f} %, within 3 % "
            f"{int(np.sum(err <= 3.0))} of {len(answers)}, ±2σ covers "
            f"{sum(a.covered for a in answers)} of {len(answers)}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=1_000_000)
    parser.add_argument("--per-noise", type=int, default=2, help="cases per type and noise")
    parser.add_argument("--duration", type=int, default=240, help="seconds of each climb")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the cases' draws")
    parser.add_argument("--types", default=",".join(TYPES))
    parser.add_argument("--wing-area", default=None, metavar="TYPE=M2",
                        help="fly TYPE with this wing area (the filter keeps openap's)")
    args = parser.parse_args(argv)
    wing: dict[str, float] = {}
    if args.wing_area:
        typecode, _, area = args.wing_area.partition("=")
        wing[typecode.upper()] = float(area)
    types = tuple(t.strip().upper() for t in args.types.split(",") if t.strip())
    print("| type | noise | truth | η (place in band) | first seen | segment | filter, defaults "
          "| η | segment posterior | η |")
    print("|---|---|---:|---:|---:|---|---:|---:|---:|---:|")
    filt, post = [], []
    for case in draw_cases(types, args.per_noise, args.seed):
        seg, f, p = evaluate(case, args.particles, args.duration, wing.get(case.typecode))
        filt.append(f)
        post.append(p)
        print(f"| {case.typecode} | {case.noise} | {case.mass_kg:,.0f} kg | {case.eta:.3f} "
              f"({case.band:.2f}) | {case.start_alt_ft:,.0f} ft | {seg} | {_cell(f)} | "
              f"{f.eta:.3f} | {_cell(p)} | {p.eta:.3f} |", flush=True)
    print()
    print("- " + summary("filter, defaults", filt))
    print("- " + summary("segment posterior", post))


if __name__ == "__main__":
    main()
