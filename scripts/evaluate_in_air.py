"""The mass answer on climbs first seen in the air, η anywhere in eq. 27's band.

Simulated with openap's physics (``simulate_climb``): B737, A320 and C550, first seen 1,500–
3,000 ft up with the speed held and the climb rate free, ISA+15 with the temperature column,
noise Σn1–Σn3, masses drawn from the upper three quarters of OEW–MTOW and η from its whole band
(seeded). Each is estimated with the command's defaults (``MassSettings``: one million
particles, σ_T 0.10, the automatic segment, which is the longest climb: there is no lift-off)
and with the segment posterior of the same segment (``segment_posterior``). Each row: error of
the mean against the truth, ±2σ, covered or not, η, and where the true η sits in its band
(0 its bottom, 1 its top).

``--whole`` adds the whole climb's kernel-free posterior (``climb_posterior``: every straight
climb above 1,500 ft in pieces of 120 s, the fuel burnt between them from openap, which the
simulation then burns too), with its per-piece thrust error σ_piece from the climb's evidence
(its default), and the same pieces combined at ``PIECE_THRUST_ERROR`` (recorded flights) and
at ``SIM_PIECE_THRUST_ERROR`` (these simulations' engine is openap's, which the thrust tables
follow to 0.1 %; ``scripts.evaluate_mass``), and the answer ``auto`` gives
(``core.mass.answer``): the whole climb where its evidence says the pieces agree, p(σ_piece ≤
0.01 | y) ≥ ½, else the segment posterior. Give ``--duration`` several pieces long.

``--from-prior`` draws the climbs from the posteriors' own prior instead: m ~ U(OEW, MTOW),
u ~ U(η_min(m), 1) and engines delivering τ ~ N(1, σ_T²) of openap's thrust (cut at ±2.5 σ_T,
``simulate_climb``'s ``thrust_factor``), where a right posterior is unbiased on average and its
±2σ covers 95 % (docs/models/mass_evaluation.md, "Is the ± honest?").

``--wing-area C550=30.0`` flies that type with another wing area (``simulate_climb``'s
``wing_area_m2``) while the filter keeps openap's: the Model 550 Citation II's 30.0 m² against
openap's C550, which is the S550's 31.83 m².

    .venv/bin/python -m scripts.evaluate_in_air [--particles 1000000] [--per-noise 2]
        [--wing-area C550=30.0] [--types B737,A320,C550] [--duration 600 --whole] [--from-prior]
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core import load_flight
from core.mass import (
    AGREE_SIGMA,
    ETA_ALLOWANCE_SIGMAS,
    PIECE_THRUST_ERROR,
    THRUST_ERROR,
    NotApplicable,
    climb_posterior,
    eta_min,
    performance,
    prepare_mass_run,
    run_prepared,
    segment_posterior,
    simulate_climb,
)
from scripts.evaluate_mass import SIM_PIECE_THRUST_ERROR

TYPES = ("B737", "A320", "C550")
START_TAS_KT = {"B737": 230.0, "A320": 220.0, "C550": 170.0}
NOISES = ("n1", "n2", "n3")
WHOLE_SIGMAS = (PIECE_THRUST_ERROR, SIM_PIECE_THRUST_ERROR)  # σ_piece of the --whole columns


@dataclass(frozen=True)
class Case:
    typecode: str
    noise: str
    mass_kg: float
    eta: float
    band: float  # where η sits in [η_min(m), 1]
    start_alt_ft: float
    seed: int
    thrust_factor: float = 1.0  # τ: the engines deliver τ times openap's thrust


@dataclass(frozen=True)
class Answer:
    error_pct: float
    two_sigma_pct: float
    covered: bool
    eta: float

    @property
    def z(self) -> float:
        """The error in σ."""
        return 2.0 * self.error_pct / self.two_sigma_pct if self.two_sigma_pct > 0 else np.inf


def draw_cases(types: tuple[str, ...], per_noise: int, seed: int, from_prior: bool = False
               ) -> list[Case]:
    """``per_noise`` cases per type and noise model, from one seeded generator; with
    ``from_prior`` from the posteriors' prior (module docstring)."""
    rng = np.random.default_rng(seed)
    cases = []
    for typecode in types:
        perf = performance(typecode)
        span = perf.mtow_kg - perf.oew_kg
        for noise in NOISES:
            for _ in range(per_noise):
                if from_prior:
                    cases.append(prior_case(rng, typecode, noise))
                    continue
                mass = float(rng.uniform(perf.oew_kg + 0.25 * span, perf.mtow_kg - 0.03 * span))
                low = float(eta_min(np.float64(mass), perf))
                eta = float(rng.uniform(low + 0.003, 1.0))
                cases.append(Case(typecode, noise, mass, eta, (eta - low) / (1.0 - low),
                                  float(rng.uniform(1500.0, 3000.0)), int(rng.integers(10_000))))
    return cases


def prior_case(rng: np.random.Generator, typecode: str, noise: str) -> Case:
    """One case drawn from the posteriors' prior (module docstring, ``--from-prior``)."""
    perf = performance(typecode)
    mass = float(rng.uniform(perf.oew_kg, perf.mtow_kg))
    low = float(eta_min(np.float64(mass), perf))
    eta = float(rng.uniform(low, 1.0))
    cut = ETA_ALLOWANCE_SIGMAS * THRUST_ERROR
    tau = float(np.clip(rng.normal(1.0, THRUST_ERROR), 1.0 - cut, 1.0 + cut))
    alt = float(rng.uniform(1500.0, 3000.0))
    return Case(typecode, noise, mass, eta, (eta - low) / (1.0 - low), alt,
                int(rng.integers(10_000)), tau)


def _answer(mass: float, std: float, eta: float, truth: float) -> Answer:
    return Answer(100.0 * (mass / truth - 1.0), 200.0 * std / truth,
                  abs(mass - truth) <= 2.0 * std, eta)


def evaluate(case: Case, particles: int, duration_s: int, wing_area_m2: float | None,
             whole: bool = False) -> tuple[str, list[Answer]]:
    """(segment, [the filter's answer, the segment posterior's, with ``whole`` also the whole
    climb's with σ_piece from its evidence, ``auto``'s and the whole climb's at each σ_piece
    of WHOLE_SIGMAS]) for one case."""
    frame = simulate_climb(case.typecode, case.mass_kg, case.eta, noise=case.noise,
                           seed=case.seed, duration_s=duration_s,
                           start_alt_ft=case.start_alt_ft,
                           start_tas_kt=START_TAS_KT.get(case.typecode, 200.0), hold="speed",
                           dT_k=15.0, temperature_column=True, wing_area_m2=wing_area_m2,
                           fuel_burn=whole, thrust_factor=case.thrust_factor)
    path = Path(tempfile.mkdtemp(prefix="evaluate_in_air_")) / "climb.csv"
    frame.to_csv(path, index=False)
    flight = load_flight(path)
    run = prepare_mass_run(flight, particles=particles, thrust_error=THRUST_ERROR)
    truth = run.segment.truth_mass_kg
    assert truth is not None
    est = run_prepared(run)
    post = segment_posterior(run.segment.observations, run.params)
    label = f"{run.segment_choice} ({run.segment.t1 - run.segment.t0:.0f} s)"
    answers = [_answer(est.mass_kg, est.mass_std_kg, est.eta, truth),
               _answer(post.mass_kg, post.mass_std_kg, post.eta_mean, truth)]
    if whole:
        climb = climb_posterior(flight)  # σ_piece from the evidence
        assert climb.truth_mass_kg is not None  # the mass at the first report
        answers.append(_answer(climb.mass_kg, climb.mass_std_kg, climb.eta, climb.truth_mass_kg))
        answers.append(answers[-1] if climb.answers else answers[1])  # auto's answer
        for sigma in WHOLE_SIGMAS:  # the same pieces, another σ_piece
            at = climb.at_piece_error(sigma)
            answers.append(_answer(at.mass_kg, at.mass_std_kg, at.eta_mean, climb.truth_mass_kg))
        label += (f", whole: {len(climb.pieces)} pieces, likeliest σ_piece "
                  f"{climb.likeliest_piece_error:g}, p(σ_piece ≤ {AGREE_SIGMA:g}) "
                  f"{climb.agreement:.2f}")
    return label, answers


def _cell(a: Answer) -> str:
    return f"{a.error_pct:+.1f} % ± {a.two_sigma_pct:.1f} %{'' if a.covered else ' **no**'}"


def summary(name: str, answers: list[Answer]) -> str:
    if not answers:
        return f"{name}: no climb counted"
    signed = np.array([a.error_pct for a in answers])
    err, z = np.abs(signed), np.array([a.z for a in answers])
    finite = z[np.isfinite(z)]  # a collapsed cloud's σ is 0
    in_sigma = "every σ 0" if not len(finite) else f"{finite.mean():+.2f}σ"
    if len(finite) > 1:
        in_sigma += f" (sd {finite.std(ddof=1):.2f}σ)"
    if 0 < len(finite) < len(z):
        in_sigma += f" over the {len(finite)} with σ > 0"
    return (f"{name}: {len(answers)} climbs, mean |error| {err.mean():.1f} %, within 3 % "
            f"{int(np.sum(err <= 3.0))} of {len(answers)}, ±2σ covers "
            f"{sum(a.covered for a in answers)} of {len(answers)}, ±1σ "
            f"{int(np.sum(np.abs(z) <= 1.0))}; mean error {signed.mean():+.1f} %, {in_sigma}, "
            f"mean ±2σ {np.mean([a.two_sigma_pct for a in answers]):.1f} %")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=1_000_000)
    parser.add_argument("--per-noise", type=int, default=2, help="cases per type and noise")
    parser.add_argument("--duration", type=int, default=240, help="seconds of each climb")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the cases' draws")
    parser.add_argument("--types", default=",".join(TYPES))
    parser.add_argument("--wing-area", default=None, metavar="TYPE=M2",
                        help="fly TYPE with this wing area (the filter keeps openap's)")
    parser.add_argument("--from-prior", action="store_true",
                        help="draw the climbs from the posteriors' prior (τ ≠ 1 among them)")
    parser.add_argument("--whole", action="store_true",
                        help="also the whole climb's posterior (fuel burnt in the simulation)")
    args = parser.parse_args(argv)
    wing: dict[str, float] = {}
    if args.wing_area:
        typecode, _, area = args.wing_area.partition("=")
        wing[typecode.upper()] = float(area)
    types = tuple(t.strip().upper() for t in args.types.split(",") if t.strip())
    names = ["filter, defaults", "segment posterior"]
    if args.whole:
        names += ["whole climb, σ_piece from its evidence"]
        names += [f"auto: whole where p(σ_piece ≤ {AGREE_SIGMA:g}) ≥ ½, else segment posterior"]
        names += [f"whole climb, σ_piece {sigma:g}" for sigma in WHOLE_SIGMAS]
    print("| type | noise | truth | η (place in band) | τ | first seen | segment | "
          + " | ".join(f"{name} | η" for name in names) + " |")
    print("|---|---|---:|---:|---:|---:|---|" + "---:|---:|" * len(names))
    found: list[list[Answer]] = [[] for _ in names]
    for case in draw_cases(types, args.per_noise, args.seed, args.from_prior):
        row = (f"| {case.typecode} | {case.noise} | {case.mass_kg:,.0f} kg | {case.eta:.3f} "
               f"({case.band:.2f}) | {case.thrust_factor:.3f} | {case.start_alt_ft:,.0f} ft | ")
        try:
            seg, answers = evaluate(case, args.particles, args.duration,
                                    wing.get(case.typecode), args.whole)
        except NotApplicable as exc:  # a weak engine of the prior's tail: no climb to fly
            print(row + f"not counted: {exc} |", flush=True)
            continue
        for column, a in zip(found, answers, strict=True):
            column.append(a)
        print(row + f"{seg} | " + " | ".join(f"{_cell(a)} | {a.eta:.3f}" for a in answers)
              + " |", flush=True)
    print()
    for name, column in zip(names, found, strict=True):
        print("- " + summary(name, column))


if __name__ == "__main__":
    main()
