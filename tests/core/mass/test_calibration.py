"""The segment posterior's ± is a claim that can be checked: on climbs drawn from its own prior,
its ±2σ must cover the truth about 95 % of the time, its ±1σ about 68 %, and the truth's rank in
the posterior must be uniform (simulation-based calibration, Talts et al. 2018).

Each climb: a type (B737, A320, C550) and a noise model (Σn1–Σn3) in turn; m ~ U(OEW, MTOW),
the setting u ~ U(η_min(m), 1) (eq. 27) and the engines delivering τ ~ N(1, σ_T²) of openap's
thrust (``scripts.evaluate_in_air.prior_case``, flown with ``simulate_climb``'s
``thrust_factor``): the prior of ``segment_posterior`` at the default σ_T. Flown with openap's
physics (L = m g cos γ, the filter's eq. 25 takes L = m g), first seen 1,500–3,000 ft up, held
speed, ISA+15. A posterior that takes the thrust-model error narrower than the flights have it
fails this (σ_T 0.05: 25 of 36 covered, mean error +0.52σ), and so does one biased along the
m–η ridge (the same files without their temperature column, so that the filter takes ISA: mean
error +0.61σ, rank distance 0.28); the default covers 35–36 of 36 on three sets of draws
(seeds 7–9), ±1σ 22–27."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from core import load_flight
from core.mass import prepare_mass_run, segment_posterior
from core.mass.simulate import simulate_climb
from scripts.evaluate_in_air import START_TAS_KT, Case, prior_case

TYPES = ("B737", "A320", "C550")
NOISES = ("n1", "n2", "n3")
CLIMBS = 36


def _draws(seed: int) -> list[Case]:
    """A type and a noise model in turn, each climb drawn from the posterior's prior."""
    rng = np.random.default_rng(seed)
    return [prior_case(rng, TYPES[k % 3], NOISES[(k // 3) % 3]) for k in range(CLIMBS)]


@pytest.mark.slow
@pytest.mark.montecarlo
def test_segment_posterior_is_calibrated_on_climbs_drawn_from_its_prior(tmp_path: Path) -> None:
    z, rank = [], []
    for k, c in enumerate(_draws(seed=8)):
        frame = simulate_climb(c.typecode, c.mass_kg, c.eta, noise=c.noise, seed=c.seed,
                               duration_s=150, start_alt_ft=c.start_alt_ft,
                               start_tas_kt=START_TAS_KT[c.typecode], hold="speed", dT_k=15.0,
                               temperature_column=True, thrust_factor=c.thrust_factor)
        path = tmp_path / f"climb{k}.csv"
        frame.to_csv(path, index=False)
        run = prepare_mass_run(load_flight(path), particles=1000)
        assert run.segment_choice == "longest"  # first seen in the air: no lift-off
        post = segment_posterior(run.segment.observations, run.params)
        truth = run.segment.truth_mass_kg
        assert truth is not None
        z.append((post.mass_kg - truth) / post.mass_std_kg)
        rank.append(float(post.mass_marginal[post.masses_kg < truth].sum()))
    z_arr, ranks = np.array(z), np.sort(rank)
    assert np.sum(np.abs(z_arr) <= 2.0) >= 31, z_arr  # 95 % claimed: 34.2 of 36 expected
    assert 17 <= np.sum(np.abs(z_arr) <= 1.0) <= 32, z_arr  # 68 %: 24.5 ± 2.8 expected
    assert abs(z_arr.mean()) <= 0.45  # no bias along the ridge (standard error 0.17)
    # the truth's rank in the posterior is uniform: Kolmogorov–Smirnov distance, 1 % level
    steps = np.arange(1, CLIMBS + 1) / CLIMBS
    distance = max(np.max(steps - ranks), np.max(ranks - (steps - 1.0 / CLIMBS)))
    assert distance <= 0.27, ranks
