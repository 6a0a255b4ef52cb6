"""A reference posterior of (m, η) for one simulated climb, against the particle filter's.

The particle filter moves m and η with a kernel at every step (Liu–West or eq. 40). This
script does without: on a grid of (m, η) around the m–η ridge it runs the same filter with m
and η held fixed (the other eight states filtered as usual, the same random numbers at every
node), takes its log evidence log p(y_1:T | y_0, m, η), and multiplies by the prior of eq. 27
(η_eff = η τ with τ ~ N(1, σ_T²) cut at ±2.5 σ_T when σ_T > 0). Its mean and spread are what
the data and the prior say, with no kernel in between; the filter's estimate and the segment
posterior of ``core.mass.segment_posterior`` (the same, with an EKF in place of the inner
filter) are printed beside it.

    .venv/bin/python -m scripts.mass_reference_posterior --case "C550 2000 ft/min, ISA, NAC"
        [--eta 1.0] [--inner 30000] [--masses 15] [--eta-width 0.008] [--filter-particles 100000]

``--case`` is a name of ``scripts.evaluate_mass.SIM_CASES``; ``--eta`` flies it at another
thrust setting. Costs masses × 9 inner runs (about 3 min at the defaults).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace

import numpy as np

from core.mass import (
    FilterParams,
    Observation,
    estimate_mass,
    initialise,
    prepare_mass_run,
    prior_density,
    ridge_centre,
    segment_posterior,
    step,
)
from scripts.evaluate_mass import SIM_CASES, SIM_THRUST_ERROR, SimCase, simulate_case

WIDE = 0.4  # σ_T of the inner runs: bounds [0.0, 2.0], so no node is clipped


def log_evidence(obs: list[Observation], params: FilterParams, mass_kg: float, eta: float,
                 seed: int) -> float:
    """log p(y_1:T | y_0, m, η) by the filter with m and η fixed (kernel off)."""
    rng = np.random.default_rng(seed)
    state = initialise(obs[0], params, rng)
    n = params.particles
    p = state.particles.replace(mass_kg=np.full(n, mass_kg, np.float32),
                                eta=np.full(n, eta, np.float32))
    state = replace(state, particles=p)
    total = 0.0
    for o in obs[1:]:
        state, snap = step(state, o, params, rng)
        total += snap.consistency.log_evidence
    return total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", required=True)
    ap.add_argument("--eta", type=float)
    ap.add_argument("--inner", type=int, default=30_000)
    ap.add_argument("--masses", type=int, default=15)
    ap.add_argument("--eta-width", type=float, default=0.008)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--filter-particles", type=int, default=100_000)
    args = ap.parse_args()
    found = [c for c in SIM_CASES if c.name == args.case]
    if not found:
        sys.exit(f"unknown case {args.case!r}; cases: " + "; ".join(c.name for c in SIM_CASES))
    case = found[0]
    if args.eta is not None:
        case = SimCase(case.name, case.typecode, case.mass_kg, args.eta, case.options)
    flight = simulate_case(case)
    run = prepare_mass_run(flight, particles=args.inner, thrust_error=WIDE,
                           segment_choice=case.choices[0])
    obs, perf = run.segment.observations, run.params.perf
    truth = float(run.segment.truth_mass_kg or case.mass_kg)
    params = replace(run.params, kernel="paper", sigma_kernel_mass_kg=1e-6,
                     sigma_kernel_eta=0.0)
    masses = np.linspace(max(0.8 * truth, perf.oew_kg), min(1.12 * truth, perf.mtow_kg),
                         args.masses)
    offsets = np.linspace(-args.eta_width, args.eta_width, 9)
    start = time.perf_counter()
    rows = []
    for m in masses:
        centre = ridge_centre(obs, params, float(m))
        for d in offsets:
            rows.append((m, centre + d, log_evidence(obs, params, float(m), centre + d,
                                                     args.seed)))
        print(f"  {m:,.0f} kg done ({time.perf_counter() - start:.0f} s)", file=sys.stderr,
              flush=True)
    m_all, e_all, le = (np.array(c) for c in zip(*rows, strict=True))
    le -= le.max()
    print(f"{case.name}, η {case.eta}, truth {truth:,.0f} kg; inner runs {args.inner} "
          f"particles, seed {args.seed}\n\n| mass | vs truth | max log evidence | at η |"
          "\n|---:|---:|---:|---:|")
    for m in masses:
        sel = m_all == m
        k = int(np.argmax(le[sel]))
        print(f"| {m:,.0f} kg | {100 * (m / truth - 1):+.1f} % | {le[sel][k]:.2f} | "
              f"{e_all[sel][k]:.3f} |")
    print("\n| | mass | error | σ | η |\n|---|---:|---:|---:|---:|")
    for te in sorted({0.0, SIM_THRUST_ERROR}):
        w = prior_density(m_all, e_all, replace(params, thrust_error=te)) * np.exp(le)
        w /= w.sum()
        mean = float(w @ m_all)
        sd = float(np.sqrt(w @ (m_all - mean) ** 2))
        print(f"| reference, σ_T {te:g} | {mean:,.0f} kg | {100 * (mean / truth - 1):+.1f} % | "
              f"{sd:,.0f} kg | {float(w @ e_all):.3f} |")
        sp = segment_posterior(obs, replace(params, thrust_error=te))
        print(f"| segment posterior (EKF), σ_T {te:g} | {sp.mass_kg:,.0f} kg | "
              f"{100 * (sp.mass_kg / truth - 1):+.1f} % | {sp.mass_std_kg:,.0f} kg | "
              f"{sp.eta_mean:.3f} |")
        for seed in range(2):
            e = estimate_mass(flight, particles=args.filter_particles, seed=seed,
                              thrust_error=te, segment_choice=case.choices[0])
            print(f"| filter, σ_T {te:g}, seed {seed} | {e.mass_kg:,.0f} kg | "
                  f"{100 * (e.mass_kg / truth - 1):+.1f} % | {e.mass_std_kg:,.0f} kg | "
                  f"{e.eta:.3f} |")


if __name__ == "__main__":
    main()
