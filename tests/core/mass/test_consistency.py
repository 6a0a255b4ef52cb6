"""Log evidence and predictive coverage of the particle filter (core.mass.consistency)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import norm

from core.flight import load_flight
from core.mass.estimate import estimate_mass
from core.mass.filter import FilterParams, initialise, step
from core.mass.noise import NOISE_MODELS, auto_noise_name
from core.mass.performance import performance
from core.mass.segment import climb_segment
from core.mass.simulate import simulate_climb
from core.mass.window import SegmentWindow

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo

B737 = performance("B737")

FIRST_40S = SegmentWindow(0, 40, relative=True)  # the first 40 s of the climb
FIRST_60S = SegmentWindow(0, 60, relative=True)  # the first 60 s of the climb


@pytest.fixture(scope="module")
def obs(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("consistency") / "sim.csv"
    simulate_climb("B737", 60000.0, 0.96, noise="n3", seed=1, duration_s=40).to_csv(
        path, index=False)
    return climb_segment(load_flight(path), "5ab737", segment=FIRST_40S).observations


def _h(p) -> np.ndarray:
    """h(x) of eq. 32–36 written out per particle, float64, shape (n, 8)."""
    f = lambda a: np.asarray(a, dtype=np.float64)  # noqa: E731
    return np.stack([f(p.x_m), f(p.y_m), f(p.z_m), f(p.vax_ms) + f(p.vwx_ms),
                     f(p.vay_ms) + f(p.vwy_ms), f(p.vz_ms), f(p.vwx_ms), f(p.vwy_ms)], axis=1)


def _direct_log_lik(snap, sigmas: np.ndarray) -> np.ndarray:
    """log N(y; h(x_i), Σ) per shown particle, from scipy's normal density (the oracle)."""
    return norm.logpdf(snap.observed[None, :], loc=_h(snap.particles),
                       scale=sigmas[None, :]).sum(axis=1)


@pytest.mark.parametrize("noise", ["n2", "n4"])
def test_evidence_of_two_steps_equals_direct_sum(obs, noise: str) -> None:
    """Resampling every step: log mean_i p(y_t | x_t^i) per step, five particles, by scipy."""
    p = FilterParams(perf=B737, noise=NOISE_MODELS[noise], particles=5, display_max=10,
                     kernel="paper")
    rng = np.random.default_rng(3)
    st = initialise(obs[0], p, rng)
    st, s1 = step(st, obs[1], p, rng)
    st, s2 = step(st, obs[2], p, rng)
    sig = NOISE_MODELS[noise].sigmas
    for s in (s1, s2):
        assert s.particles.mass_kg.size == 5  # every particle is shown: the prior cloud
        direct = logsumexp(_direct_log_lik(s, sig)) - np.log(5)
        assert s.consistency.log_evidence == pytest.approx(direct, abs=2e-3)


def test_evidence_with_carried_weights_is_the_path_product(obs) -> None:
    """No resampling: log p̂(y_1, y_2) = log (1/N) Σ_i p(y_1 | x_1^i) p(y_2 | x_2^i)."""
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n4"], particles=6, display_max=10,
                     kernel="paper",
                     resample_below=1e-12)
    rng = np.random.default_rng(4)
    st = initialise(obs[0], p, rng)
    st, s1 = step(st, obs[1], p, rng)
    st, s2 = step(st, obs[2], p, rng)
    assert not s1.extra["resampled"] and not s2.extra["resampled"]
    assert np.array_equal(s2.ancestors, np.arange(6))  # particle i at t2 descends from i
    sig = NOISE_MODELS["n4"].sigmas
    path = _direct_log_lik(s1, sig) + _direct_log_lik(s2, sig)
    total = s1.consistency.log_evidence + s2.consistency.log_evidence
    assert total == pytest.approx(logsumexp(path) - np.log(6), abs=2e-3)
    # the second step alone is log Σ_i w_1^i p(y_2 | x_2^i) with the carried w_1
    w1 = _direct_log_lik(s1, sig)
    w1 -= logsumexp(w1)
    assert s2.consistency.log_evidence == pytest.approx(
        logsumexp(w1 + _direct_log_lik(s2, sig)), abs=2e-3)


def test_pit_is_the_mixture_cdf_at_the_observation(obs) -> None:
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n3"], particles=7, display_max=10,
                     kernel="paper")
    rng = np.random.default_rng(5)
    st = initialise(obs[0], p, rng)
    _, s = step(st, obs[1], p, rng)
    sig = NOISE_MODELS["n3"].sigmas
    direct = norm.cdf(s.observed[None, :], loc=_h(s.particles), scale=sig[None, :]).mean(axis=0)
    assert np.allclose(s.consistency.pit, direct, atol=1e-5)
    inside = int(((direct >= 0.025) & (direct <= 0.975)).sum())
    assert s.consistency.observed == 8 and s.consistency.inside == inside


def _cloud(n: int, rng: np.random.Generator):
    """n particles spread around the climb's second observation (float32, as the filter's)."""
    from core.mass.dynamics import STATE_FIELDS, PointMassState

    return PointMassState(**{f: (rng.normal(0.0, 30.0, n)).astype(np.float32)
                             for f in STATE_FIELDS})


@pytest.mark.parametrize("hot", [3, 99_998])
def test_the_pit_of_a_collapsed_cloud_with_carried_weights(hot: int) -> None:
    """All the weight on one particle that the stride subsample of 100,000 (every 7th) skips:
    the PIT is that particle's own normal CDF, not NaN (the cloud is not lost)."""
    from core.mass.consistency import PIT_MAX_PARTICLES, predicted_components, predictive_pit

    n = 100_000
    assert hot % -(-n // PIT_MAX_PARTICLES) != 0  # a particle the stride skips
    cloud = _cloud(n, np.random.default_rng(11))
    w = np.zeros(n)
    w[hot] = 1.0
    y, var = np.full(8, 5.0), np.full(8, 400.0)
    h = np.array([np.float64(c[hot]) for c in predicted_components(cloud)])
    expected = norm.cdf(y, loc=h, scale=np.sqrt(var))
    assert np.allclose(predictive_pit(cloud, y, var, w), expected, atol=1e-12)


def test_the_pit_by_weight_matches_the_whole_mixture() -> None:
    """Uneven carried weights over 100,000 particles: the subsample's PIT is the weighted
    mixture CDF of them all, within the Monte-Carlo error the module states (0.004)."""
    from core.mass.consistency import predicted_components, predictive_pit

    rng = np.random.default_rng(12)
    n = 100_000
    cloud = _cloud(n, rng)
    w = rng.exponential(1.0, n) ** 4
    w /= w.sum()
    y, var = np.linspace(-40.0, 40.0, 8), np.full(8, 100.0)
    whole = np.array([np.dot(w, norm.cdf(y[j], loc=np.asarray(c, dtype=np.float64),
                                         scale=10.0))
                      for j, c in enumerate(predicted_components(cloud))])
    assert np.allclose(predictive_pit(cloud, y, var, w), whole, atol=0.004)


def test_missing_components_are_left_out(obs) -> None:
    from dataclasses import replace

    p = FilterParams(perf=B737, noise=NOISE_MODELS["n3"], particles=5, display_max=10,
                     kernel="paper")
    rng = np.random.default_rng(6)
    st = initialise(obs[0], p, rng)
    no_wind = replace(obs[1], vwx_ms=float("nan"), vwy_ms=float("nan"))
    _, s = step(st, no_wind, p, rng)
    assert s.consistency.observed == 6 and np.isnan(s.consistency.pit[6:]).all()
    sig = NOISE_MODELS["n3"].sigmas[:6]
    ll = norm.logpdf(s.observed[None, :6], loc=_h(s.particles)[:, :6], scale=sig).sum(axis=1)
    assert s.consistency.log_evidence == pytest.approx(logsumexp(ll) - np.log(5), abs=2e-3)


def _flight_without_nac(tmp_path, noise: str, seed: int):
    frame = simulate_climb("B737", 54000.0 + 2000.0 * seed, 0.95, noise=noise, seed=30 + seed,
                           duration_s=60, wind=(4.0, -6.0))
    path = tmp_path / f"{noise}.csv"
    frame.drop(columns=["nacp", "nacv"]).to_csv(path, index=False)
    return load_flight(path)


def test_noise_model_evidence_picks_the_true_model_without_nac(tmp_path) -> None:
    """NACp/NACv missing (auto would say n3): the evidence picks the simulated model."""
    assert auto_noise_name(None, None) == "n3"
    picked = {}
    for k, true in enumerate(NOISE_MODELS):
        flight = _flight_without_nac(tmp_path, true, k)
        est = estimate_mass(flight, target="5ab737", segment=FIRST_60S, particles=1500,
                            noise_model="evidence", seed=0)
        assert set(est.evidence) == set(NOISE_MODELS)
        best = max(est.evidence, key=lambda m: est.evidence[m]["log_evidence"])
        assert est.noise_model == best
        picked[true] = est.noise_model
        # the chosen run is the reported one, its consistency numbers with it
        assert est.log_evidence == est.evidence[best]["log_evidence"]
        if true == "n1":
            j = est.to_json()
            json.dumps(j)  # serialisable
            assert j["noise_model"] == best and set(j["evidence"]) == set(NOISE_MODELS)
            assert set(j["consistency"]) == {"log_evidence", "predictive_inside_95"}
    assert sum(picked[m] == m for m in picked) >= 3, picked


def test_coverage_near_95_with_the_true_model_and_low_when_too_narrow(tmp_path) -> None:
    flight = _flight_without_nac(tmp_path, "n3", 0)
    kw = dict(target="5ab737", segment=FIRST_60S, particles=1500, seed=1)
    right = estimate_mass(flight, noise_model="n3", **kw)
    narrow = estimate_mass(flight, noise_model="n1", **kw)
    assert 0.88 <= right.predictive_inside_95 <= 1.0
    assert narrow.predictive_inside_95 < 0.5
    assert narrow.log_evidence < right.log_evidence
    h = right.history
    assert len(h["log_evidence"]) == len(h["t"]) and h["log_evidence"][0] == 0.0
    assert np.isnan(h["predictive_inside"][0]) and 0.0 <= h["predictive_inside"][-1] <= 1.0
    assert right.to_json()["history"]["predictive_inside"][0] is None  # JSON has no NaN


def test_cli_noise_model_evidence_writes_all_four(tmp_path, capsys) -> None:
    from tests.conftest import SAMPLES
    from viz_app.cli import main

    out = tmp_path / "ev.json"
    assert main(["estimate", "--flight", str(SAMPLES / "climb_BAW3AK_LFBO.csv"),
                 "--aircraft", "a320", "--particles", "1500", "--noise-model", "evidence",
                 "--json", str(out)]) == 0
    mass = json.loads(out.read_text())["mass"]
    ev = mass["evidence"]
    assert list(ev) == ["n1", "n2", "n3", "n4"]
    assert mass["noise_model"] == max(ev, key=lambda m: ev[m]["log_evidence"])
    assert mass["consistency"]["log_evidence"] == ev[mass["noise_model"]]["log_evidence"]
    assert 0.0 <= mass["consistency"]["predictive_inside_95"] <= 1.0
    assert "log evidence by noise model" in capsys.readouterr().out


def test_liu_west_kernel_on_a_cloud_of_two_ancestors() -> None:
    """A collapsed cloud (two distinct particles, |corr| = 1) still moves: no Cholesky error."""
    from core.mass.dynamics import PointMassState
    from core.mass.filter import _kernel, gaussian

    n = 5000  # as found on a simulated n4 climb filtered with n1: 2,760 and 2,240 copies
    first = np.arange(n) < 2760
    m = np.where(first, 37_600.0, 40_780.688).astype(np.float32)
    eta = np.where(first, 0.91909856, 0.97313112).astype(np.float32)
    z = np.zeros(n, dtype=np.float32)
    cloud = PointMassState(mass_kg=m, eta=eta, x_m=z, y_m=z, z_m=z + 3000, vax_ms=z + 100,
                           vay_ms=z, vz_ms=z, vwx_ms=z, vwy_ms=z)
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n1"], particles=n, kernel="liu-west")
    moved = _kernel(cloud, p, gaussian(np.random.default_rng(0), 3 * n))
    assert np.isfinite(moved.mass_kg).all() and np.unique(moved.mass_kg).size > 2
    # the mean is kept but for the particles the kernel pushes below OEW (clipped, eq. 27)
    assert moved.mass_kg.mean() == pytest.approx(m.mean(), rel=0.01)


def test_evidence_mode_runs_four_filters_and_keeps_the_winners_snapshots(
        tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Four runs, not five: the winner's snapshots come from its own evidence run, the same as
    a run of the winner alone (same seed and data)."""
    import core.mass.estimate as estimate
    from core.mass.estimate import choose_by_evidence, prepare_mass_run, run_prepared

    flight = _flight_without_nac(tmp_path, "n2", 1)
    run = prepare_mass_run(flight, target="5ab737", segment=FIRST_60S, particles=1500, seed=0,
                           noise_model="evidence")
    calls = []
    real = estimate.run_mass_filter

    def counted(*args, **kw):
        calls.append(args[1].noise.name)
        return real(*args, **kw)

    monkeypatch.setattr(estimate, "run_mass_filter", counted)
    kept: list = []
    est = choose_by_evidence(run, snapshots=kept)
    assert calls == list(NOISE_MODELS)
    alone: list = []
    winner = run_prepared(estimate.replace(
        run, params=estimate.replace(run.params, noise=NOISE_MODELS[est.noise_model]),
        settings=estimate.replace(run.settings, noise_model=est.noise_model)), keep=alone)
    assert len(kept) == len(alone) == len(est.history["t"])
    assert [s.mass_mean_kg for s in kept] == [s.mass_mean_kg for s in alone]
    assert winner.log_evidence == est.log_evidence
