"""No posterior leaves its prior's support: over types, noise models, kernels, resamplers,
thrust-model errors and seeds, every particle the filter shows and every summary it reports lie
in [OEW, MTOW] × [eq. 27's lower bound at that mass, the upper bound], both widened by the
thrust-model error σ_T as the filter's prior is (``FilterParams.eta_bounds``; at σ_T = 0 the
band of eq. 27 itself), and the segment posterior puts no weight where its prior is zero."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import given, settings
from hypothesis import strategies as st

from core.flight import load_flight
from core.mass import (
    KERNELS,
    RESAMPLERS,
    MassSettings,
    prepare_mass_run,
    run_mass_filter,
    segment_posterior,
)
from core.mass.segment_posterior import prior_density
from core.mass.simulate import simulate_climb

TYPES = {"A320": 64_000.0, "B737": 58_000.0, "C550": 5_800.0}
SLACK = 1e-4  # float32 particles against float64 bounds


@functools.cache
def _climb(typecode: str, tmp: str) -> Path:
    df = simulate_climb(typecode, TYPES[typecode], 0.95, noise="n3", seed=4, duration_s=40)
    path = Path(tmp) / f"{typecode}.csv"
    pd.DataFrame(df).to_csv(path, index=False)
    return path


@settings(max_examples=12, deadline=None, derandomize=True)
@given(typecode=st.sampled_from(sorted(TYPES)), noise=st.sampled_from(["n1", "n2", "n3", "n4"]),
       kernel=st.sampled_from(KERNELS), resampling=st.sampled_from(sorted(RESAMPLERS)),
       thrust_error=st.sampled_from([0.0, 0.02, 0.1, 0.3]), seed=st.integers(0, 10_000))
def test_no_particle_or_summary_leaves_the_prior(tmp_path_factory, typecode: str, noise: str,
                                                 kernel: str, resampling: str,
                                                 thrust_error: float, seed: int) -> None:
    tmp = str(tmp_path_factory.getbasetemp())
    flight = load_flight(_climb(typecode, tmp))
    run = prepare_mass_run(flight, MassSettings(
        particles=400, noise_model=noise, kernel=kernel, resampling=resampling,
        thrust_error=thrust_error, seed=seed, segment_choice="longest"), aircraft=typecode)
    perf, params = run.params.perf, run.params
    for snap in run_mass_filter(run.segment.observations, params, seed):
        m = np.asarray(snap.particles.mass_kg, dtype=np.float64)
        eta = np.asarray(snap.particles.eta, dtype=np.float64)
        low, high = params.eta_bounds(m)
        assert np.all(m >= perf.oew_kg * (1 - SLACK)) and np.all(m <= perf.mtow_kg * (1 + SLACK))
        assert np.all(eta >= low - SLACK) and np.all(eta <= high + SLACK)
        assert perf.oew_kg <= snap.mass_mean_kg <= perf.mtow_kg
        lowest = params.eta_bounds(np.array([perf.oew_kg]))[0][0]
        assert lowest - SLACK <= snap.eta_mean <= high + SLACK


def test_the_segment_posterior_has_no_weight_outside_its_prior(tmp_path) -> None:
    flight = load_flight(_climb("A320", str(tmp_path)))
    for thrust_error in (0.0, 0.1):
        run = prepare_mass_run(flight, MassSettings(particles=400, thrust_error=thrust_error,
                                                    segment_choice="longest"), aircraft="A320")
        post = segment_posterior(run.segment.observations, run.params)
        prior = prior_density(post.masses_kg[:, None], post.eta, run.params)
        assert post.weights.sum() > 0 and np.all(post.weights[prior == 0.0] == 0.0)
        assert (prior == 0.0).any() or thrust_error > 0  # the band's edges are on the grid
