"""The compiled particle-filter pass (core.mass.fused) against the numpy step it replaces."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from core.mass import fused, fused_resample
from core.mass.dynamics import STATE_FIELDS, Conditions, PointMassState
from core.mass.filter import (
    FilterParams,
    Observation,
    propagate_weigh,
    run_mass_filter,
)
from core.mass.noise import NOISE_MODELS
from core.mass.normals import step_key
from core.resampling import residual
from tests.conftest import ROOT
from tests.core.mass.conftest import B737, N, assert_same, cloud, sim_observations

pytestmark = [pytest.mark.skipif(not fused.AVAILABLE, reason="numba not installed"),
              pytest.mark.montecarlo]  # outcome claims: `make test-cpu` reruns them


def both(params: FilterParams, p: PointMassState, cond: Conditions, y: np.ndarray,
         prev_w: np.ndarray | None, seed: int = 0):
    key = step_key(np.random.default_rng(seed))
    var = params.noise.sigmas ** 2 + np.linspace(0.0, 2.0, 8)
    ref = propagate_weigh(p, replace(params, compiled=False), 1.0, cond, key, y, var, prev_w)[:3]
    new = propagate_weigh(p, params, 1.0, cond, key, y, var, prev_w)[:3]
    return ref, new


@pytest.mark.parametrize("kernel", ["paper", "liu-west"])
@pytest.mark.parametrize("case", ["clean ISA", "hot, flaps, take-off thrust, weighted"])
def test_pass_equals_the_numpy_functions(kernel: str, case: str) -> None:
    rng = np.random.default_rng(3)
    p = cloud(rng)
    params = FilterParams(perf=B737, noise=NOISE_MODELS["n3"], particles=N, kernel=kernel,
                          sigma_kernel_psi_deg=20.0)  # ψ kernel beyond its series too
    y = np.array([140.0, 12.0, 2013.0, 143.0, 8.0, 12.5, 3.5, -1.5])
    prev_w = None
    cond = Conditions()
    if case != "clean ISA":
        params = replace(params, flap_deg=5.0, takeoff_thrust=True, thrust_error=0.1)
        cond = replace(params.conditions(Observation(0, *[0.0] * 8, dT_k=15.0)), dT_k=15.0)
        y[[1, 6]] = np.nan  # not observed: left out of eq. 39
        prev_w = rng.random(N) ** 4
        prev_w /= prev_w.sum()
    ref, new = both(params, p, cond, y, prev_w)
    assert np.ptp(ref[1]) > 10.0  # the weights discriminate: a real comparison
    assert_same(ref, new)


def test_pass_in_several_chunks_equals_the_numpy_functions() -> None:
    """More particles than one chunk of the parallel pass, and not a multiple of it."""
    n = 3 * fused.CHUNK + 123
    rng = np.random.default_rng(12)
    p = cloud(rng, n=n)
    params = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=n, kernel="liu-west")
    y = np.array([140.0, 12.0, 2013.0, 143.0, 8.0, 12.5, 3.5, -1.5])
    prev_w = rng.random(n) ** 4
    ref, new = both(params, p, Conditions(), y, prev_w / prev_w.sum())
    assert_same(ref, new)


def test_residual_resampling_draws_the_same_ancestors() -> None:
    rng = np.random.default_rng(7)
    cases = [rng.random(10_000) ** 8, rng.random(1000) ** 40, np.full(49, 1 / 49),
             np.eye(1, 500, 17)[0], np.r_[rng.random(300), np.zeros(50)], np.ones(1)]
    for w in cases:
        w = w / w.sum()
        for seed in range(3):
            a = residual(w, np.random.default_rng(seed))
            b = fused_resample.residual(w, np.random.default_rng(seed))
            np.testing.assert_array_equal(b, a)
    with pytest.raises(ValueError, match="non-negative"):
        fused_resample.residual(np.array([0.5, -0.1, 0.6]), rng)


def test_compiled_resampling_and_gather_equal_numpy() -> None:
    """The compiled residual resampling and gather: numpy's ancestors and ``p.take`` of them,
    bit for bit, with the gather on the threads; the residuals near the start, near the end,
    on half the particles, or absorbed in the cumulative sum."""
    rng = np.random.default_rng(8)
    n = 2 * fused.CHUNK + 7
    p = cloud(rng, n=n)
    tiny = np.r_[1.0, np.full(n - 1, 1e-18)]  # residuals below the sum's round-off
    for w in (rng.random(n) ** 12, np.r_[np.zeros(n - 3), 1.0, 2.0, 0.5], np.ones(n),
              np.r_[1.0, 3.0, np.zeros(n - 2)], np.r_[rng.random(n // 2) ** 40,
                                                      np.zeros(n - n // 2)], tiny):
        w = w / w.sum()
        for seed in range(2):
            ancestors = fused_resample.residual(w, np.random.default_rng(seed))
            posterior = fused_resample.take(p, ancestors)
            expected = residual(w, np.random.default_rng(seed))
            np.testing.assert_array_equal(ancestors, expected)
            for f in STATE_FIELDS:
                np.testing.assert_array_equal(getattr(posterior, f),
                                              getattr(p, f)[expected], err_msg=f)


@pytest.mark.parametrize("resample_below", [1.0, 0.05])
def test_same_seed_same_run(resample_below: float) -> None:
    """A whole run from one seed: the same particles, weights and ancestors at every step."""
    obs = sim_observations()
    params = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=20_000,
                          kernel="liu-west", resample_below=resample_below)
    runs = [list(run_mass_filter(obs, replace(params, compiled=c), seed=5)) for c in (True,
                                                                                     False)]
    for a, b in zip(*runs, strict=True):
        assert (a.mass_mean_kg, a.mass_std_kg, a.eta_mean, a.eta_std, a.ess) == \
            (b.mass_mean_kg, b.mass_std_kg, b.eta_mean, b.eta_std, b.ess)
        np.testing.assert_array_equal(a.ancestors, b.ancestors)
        np.testing.assert_array_equal(a.log_weights, b.log_weights)
        np.testing.assert_array_equal(a.particles.mass_kg, b.particles.mass_kg)
        np.testing.assert_allclose(a.predicted, b.predicted, rtol=1e-5, atol=1e-4)
    assert any(not s.extra["resampled"] for s in runs[0][1:]) == (resample_below < 1.0)
    # the data were weighed: the ESS fell to a few % of N (measured over seeds 0–9 with
    # numpy's default and its baseline SIMD kernels: at most 4.1 %); the final σ of one
    # seed is a draw (0.36–0.84 of the initial σ over seeds 0–19), not asked
    assert min(s.ess for s in runs[0][1:]) < 0.2 * params.particles


@pytest.mark.parametrize("resample_below", [1.0, 0.3])
def test_resampling_beside_the_check_changes_nothing(monkeypatch, resample_below: float) -> None:
    """From ``BESIDE_MIN`` particles the resampling runs on a thread beside the predictive
    check (and the moments): the same run, step for step, as one after the other."""
    import core.mass.filter as filter_module

    obs = sim_observations(5)
    params = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=fused.CHUNK + 3,
                          kernel="liu-west", resample_below=resample_below)
    assert params.particles >= filter_module.BESIDE_MIN
    beside = list(run_mass_filter(obs, params, seed=4))
    monkeypatch.setattr(filter_module, "BESIDE_MIN", 1 << 40)
    serial = list(run_mass_filter(obs, params, seed=4))
    for a, b in zip(beside, serial, strict=True):
        assert (a.mass_mean_kg, a.mass_std_kg, a.eta_mean, a.ess) == \
            (b.mass_mean_kg, b.mass_std_kg, b.eta_mean, b.ess)
        np.testing.assert_array_equal(a.ancestors, b.ancestors)
        np.testing.assert_array_equal(a.consistency.pit, b.consistency.pit)
    assert any(s.extra["resampled"] for s in beside[1:])


def test_display_subsample_from_the_pass_equals_numpy() -> None:
    """The pass writes every k-th particle for the display, across chunk and sub-block edges
    (k not dividing them)."""
    obs = sim_observations(4)
    params = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=2 * fused.CHUNK + 5,
                          kernel="liu-west", display_max=777)
    runs = [list(run_mass_filter(obs, replace(params, compiled=c), seed=3)) for c in (True,
                                                                                     False)]
    for a, b in zip(*runs, strict=True):
        assert a.particles.mass_kg.size == b.display_index.size > 700
        for f in STATE_FIELDS:
            np.testing.assert_array_equal(getattr(a.particles, f), getattr(b.particles, f))


@pytest.mark.skipif(not fused.AVAILABLE or fused.numba.config.NUMBA_NUM_THREADS < 2,
                    reason="one thread only")
def test_the_number_of_threads_changes_nothing() -> None:
    """The pass's sums are taken chunk by chunk in a fixed order: one thread or all, the same
    run to the last bit, E[h(x)] included."""
    obs = sim_observations(8)
    params = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=2 * fused.CHUNK + 5,
                          kernel="liu-west")
    numba = fused.numba
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = list(run_mass_filter(obs, params, seed=2))
    finally:
        numba.set_num_threads(before)
    many = list(run_mass_filter(obs, params, seed=2))
    for a, b in zip(one, many, strict=True):
        np.testing.assert_array_equal(a.predicted, b.predicted)
        np.testing.assert_array_equal(a.ancestors, b.ancestors)
        np.testing.assert_array_equal(a.particles.eta, b.particles.eta)
        assert (a.mass_mean_kg, a.mass_std_kg, a.ess) == (b.mass_mean_kg, b.mass_std_kg, b.ess)


def test_filters_in_several_threads_at_once() -> None:
    """The app runs filters in threads: numba's parallel calls are taken one at a time (the
    workqueue layer aborts the process on concurrent calls), and each run is as if alone,
    with many particles and with few (whose gather must be serial code, also when loaded from
    numba's disk cache)."""
    code = ("import threading\n"
            "from tests.core.mass.conftest import sim_observations\n"
            "from core.mass.filter import FilterParams, run_mass_filter\n"
            "from core.mass.noise import NOISE_MODELS\n"
            "from core.mass.performance import performance\n"
            "p = FilterParams(perf=performance('B737'), noise=NOISE_MODELS['n2'], "
            "particles=70000)\n"
            "obs = sim_observations(6)\n"
            "small = p.__class__(**{**p.__dict__, 'particles': 2000})\n"
            "run = lambda s, q=p: [x.mass_mean_kg for x in run_mass_filter(obs, q, seed=s)]\n"
            "for q in (p, small):  # the gather on numba's threads, and on the caller's\n"
            "    alone = [run(s, q) for s in range(3)]\n"
            "    out = {}\n"
            "    ts = [threading.Thread(target=lambda s=s: out.update({s: run(s, q)})) "
            "for s in range(3)]\n"
            "    [t.start() for t in ts]; [t.join() for t in ts]\n"
            "    assert [out[s] for s in range(3)] == alone, (out, alone)\n"
            "import numba; print(numba.threading_layer())\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr


def test_falls_back_to_numpy_without_numba() -> None:
    code = ("import sys; sys.modules['numba'] = None\n"
            "from core.mass import fused; assert not fused.AVAILABLE\n"
            "from tests.core.mass.conftest import sim_observations\n"
            "from core.mass.filter import FilterParams, run_mass_filter\n"
            "from core.mass.noise import NOISE_MODELS\n"
            "from core.mass.performance import performance\n"
            "p = FilterParams(perf=performance('B737'), noise=NOISE_MODELS['n2'], "
            "particles=2000)\n"
            "print(list(run_mass_filter(sim_observations(5), p, seed=1))[-1].mass_mean_kg)\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 37_000 < float(out.stdout.split()[-1]) < 70_000
