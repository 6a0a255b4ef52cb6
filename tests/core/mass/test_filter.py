"""SIR particle filter (Sun et al. Algorithm 1), segment selection, estimate, simulator."""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import ParameterError
from core.flight import load_flight
from core.mass.dynamics import eta_min
from core.mass.estimate import converged_after, estimate_mass
from core.mass.filter import FilterParams, initialise, log_likelihood, run_mass_filter, step
from core.mass.noise import NOISE_MODELS
from core.mass.performance import performance
from core.mass.segment import NotApplicable, climb_segment
from core.mass.simulate import simulate_climb
from core.mass.target import pick_target
from core.mass.window import SegmentWindow
from core.resampling import normalise_log_weights

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo

B737 = performance("B737")


@pytest.fixture(scope="module")
def sim_flight(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("mass") / "sim.csv"
    simulate_climb("B737", 60000.0, 0.96, noise="n2", seed=0, duration_s=110).to_csv(
        path, index=False)
    return load_flight(path)


@pytest.fixture(scope="module")
def sim_obs(sim_flight):
    return climb_segment(sim_flight, "5ab737").observations


def test_initial_particles_obey_eq_27(sim_obs) -> None:
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=50_000, thrust_error=0.0)
    st = initialise(sim_obs[0], p, np.random.default_rng(0))
    m, eta = st.particles.mass_kg.astype(float), st.particles.eta.astype(float)
    assert m.min() >= B737.oew_kg - 0.01 and m.max() <= B737.mtow_kg + 0.01
    assert np.all(eta <= 1.0 + 1e-6)
    assert np.all(eta >= eta_min(m, B737) - 1e-5)  # eq. 27, float32 rounding
    # uniform in mass (line 6): mean near the middle of [OEW, MTOW]
    assert m.mean() == pytest.approx((B737.oew_kg + B737.mtow_kg) / 2, rel=0.01)


def test_eq_27_holds_after_steps(sim_obs) -> None:
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=5_000, thrust_error=0.0)
    rng = np.random.default_rng(1)
    st = initialise(sim_obs[0], p, rng)
    for obs in sim_obs[1:6]:
        st, _ = step(st, obs, p, rng)
    m, eta = st.particles.mass_kg.astype(float), st.particles.eta.astype(float)
    assert np.all(eta >= eta_min(m, B737) - 1e-5) and np.all(eta <= 1.0)


def test_thrust_error_widens_eq_27_by_its_allowance(sim_obs) -> None:
    """σ_T = 0.08: effective η = η τ, inside [η_min(m) (1 − 0.2), 1.2] (2.5 σ_T) at every step."""
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=20_000, thrust_error=0.08)
    rng = np.random.default_rng(1)
    st = initialise(sim_obs[0], p, rng)
    eta0 = st.particles.eta.astype(float)
    assert 0.1 < np.mean(eta0 > 1.0) < 0.4  # a model error allowance above 1, not a wall
    assert eta0.std() > 1.5 * np.std(rng.uniform(eta_min(np.full(20_000, 55_000.0), B737), 1.0))
    for obs in sim_obs[1:6]:
        st, _ = step(st, obs, p, rng)
    m, eta = st.particles.mass_kg.astype(float), st.particles.eta.astype(float)
    assert np.all(eta <= 1.2 + 1e-5) and np.all(eta >= eta_min(m, B737) * 0.8 - 1e-5)


def test_log_weights_survive_linear_underflow(sim_obs) -> None:
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n1"], particles=10_000)
    st = initialise(sim_obs[0], p, np.random.default_rng(2))
    y = sim_obs[1].vector
    y[:2] -= st.origin_xy
    y[2] += 2000.0  # 1 km off in altitude at σ_z = 2 m: exp(-½ (1000/2)²) = 0
    logw = log_likelihood(st.particles, y, NOISE_MODELS["n1"].sigmas ** 2)
    assert np.all(np.exp(logw.astype(np.float64)) == 0.0)  # linear form underflows
    w, _ = normalise_log_weights(logw)
    assert np.isfinite(w).all() and w.sum() == pytest.approx(1.0, abs=1e-12)
    assert w.max() > 0


def test_snapshot_weights_and_fields(sim_obs) -> None:
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=30_000, display_max=1000)
    snaps = list(run_mass_filter(sim_obs[:5], p, seed=4))
    assert len(snaps) == 5
    s = snaps[-1]
    assert s.display_index.size == 1000 and s.particles.mass_kg.size == 1000
    assert s.ancestors.shape == (1000,) and s.ancestors.max() < 30_000
    assert 1.0 <= s.ess <= 30_000
    assert np.all(s.log_weights <= 0.0)
    assert snaps[0].ess == 30_000
    # predicted observation is near the observed one (m, m/s)
    assert np.all(np.abs(s.predicted[:3] - s.observed[:3]) < 50.0)


def test_same_seed_identical_runs(sim_obs) -> None:
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=5_000)
    a = list(run_mass_filter(sim_obs[:20], p, seed=7))
    b = list(run_mass_filter(sim_obs[:20], p, seed=7))
    c = list(run_mass_filter(sim_obs[:20], p, seed=8))
    assert [s.mass_mean_kg for s in a] == [s.mass_mean_kg for s in b]
    assert np.array_equal(a[-1].ancestors, b[-1].ancestors)
    assert a[-1].mass_mean_kg != c[-1].mass_mean_kg


def test_step_is_pure(sim_obs) -> None:
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=2_000)
    st = initialise(sim_obs[0], p, np.random.default_rng(0))
    before = st.particles.mass_kg.copy(), st.particles.x_m.copy()
    step(st, sim_obs[1], p, np.random.default_rng(1))
    assert np.array_equal(before[0], st.particles.mass_kg)
    assert np.array_equal(before[1], st.particles.x_m)


@pytest.mark.slow
def test_experiment_va_assumed_n2(sim_flight) -> None:
    """Paper V.A: B737-700, 60 t, η 0.96, Σn2 noise, assumed Σn2 (50k particles, 4 seeds).

    With the Liu–West kernel (estimate_mass's default) the runs are within 3 % (the median;
    each within 4 %, η within 0.02), agree within their reported ±2σ, and ±2σ covers the truth
    in ≥ 3 of 4. Measured over seeds 0–19 with numpy's default and its baseline SIMD kernels
    (40 runs): +0.4 to +2.4 % (mean 1.4, σ 0.5: 3 % would be 3σ for each of four runs), η
    −0.003 to +0.009, within 1.1 σ of the truth, every run converged; any 4 of the 20 seeds
    agree within 2σ.
    """
    runs = [estimate_mass(sim_flight, particles=50_000, noise_model="n2", seed=s,
                          thrust_error=0.0) for s in range(4)]
    masses = np.array([e.mass_kg for e in runs])
    stds = np.array([e.mass_std_kg for e in runs])
    etas = np.array([e.eta for e in runs])
    assert np.median(np.abs(masses / 60000.0 - 1.0)) < 0.03, masses
    assert np.all(np.abs(masses / 60000.0 - 1.0) < 0.04), masses
    assert np.all(np.abs(etas - 0.96) < 0.02)
    assert np.sum(np.abs(masses - 60000.0) <= 2 * stds) >= 3
    assert masses.max() - masses.min() <= 2 * stds.min()  # seeds agree within ±2σ
    assert all(e.converged_after_s is not None for e in runs)


@pytest.mark.slow
def test_experiment_va_n4_is_wider(sim_flight) -> None:
    """V.A: the model is exact (σ_T = 0), as in the paper; Σn4 gives a wider band than Σn2.

    One seed's ratio is a draw, the paper kernel's most (its cloud collapses onto a few
    ancestors). Measured over seeds 0–19 with numpy's default and its baseline SIMD kernels
    (40 runs each): paper kernel at 30k particles 0.68–6.6 (5 of 40 below 1.5, 2 below 1),
    at 10k 1.52–8.0, so the median of three seeds at 10k is asked; Liu–West at 30k 2.0–4.0.
    """
    ratios = []
    for seed in range(3):
        n2 = estimate_mass(sim_flight, particles=10_000, noise_model="n2", seed=seed,
                           kernel="paper", thrust_error=0.0)
        n4 = estimate_mass(sim_flight, particles=10_000, noise_model="n4", seed=seed,
                           kernel="paper", thrust_error=0.0)
        assert B737.oew_kg <= n4.mass_kg <= B737.mtow_kg
        ratios.append(n4.mass_std_kg / n2.mass_std_kg)
    assert np.median(ratios) > 1.3, ratios
    lw2 = estimate_mass(sim_flight, particles=30_000, noise_model="n2", seed=0, thrust_error=0.0)
    lw4 = estimate_mass(sim_flight, particles=30_000, noise_model="n4", seed=0, thrust_error=0.0)
    assert lw4.mass_std_kg > 1.5 * lw2.mass_std_kg


def test_estimate_json_and_auto_noise(sim_flight) -> None:
    est = estimate_mass(sim_flight, particles=3_000, seed=0)
    j = est.to_json()
    assert set(j) == {"icao24", "typecode", "noise_model", "particles", "seed", "segment",
                      "mass_kg", "mass_std_kg", "eta", "eta_std", "converged_after_s",
                      "history", "consistency", "segment_choice", "segment_reason",
                      "collapse", "misfit", "temperature_source", "thrust_error",
                      "answered_by", "answer_reason"}
    assert j["answered_by"] == "particle filter"  # estimate_mass: the filter, whatever answers
    assert set(j["history"]) == {"t", "mass_kg", "mass_std_kg", "eta", "eta_std", "ess",
                                 "log_evidence", "predictive_inside"}
    assert j["noise_model"] == "n2"  # NACp 10 / NACv 3 in the simulated file
    assert j["typecode"] == "B737" and len(j["history"]["t"]) >= 30
    assert any("truth" in line for line in est.summary_lines())


def test_converged_after_rule() -> None:
    t = np.arange(6.0)
    mean = np.array([50e3, 58e3, 60.5e3, 59.5e3, 60.2e3, 60e3])
    std = np.array([9e3, 2e3, 1e3, 1e3, 900, 800])
    assert converged_after(t, mean, std, prior_std=9350.0) == 2.0
    assert converged_after(t, mean, np.full(6, 9e3), prior_std=9350.0) is None


def test_segment_rule_and_pick_target(sim_flight) -> None:
    seg = climb_segment(sim_flight, "5ab737")
    assert seg.wind_source == "air vector"
    assert 30 <= seg.t1 - seg.t0 <= 120
    assert pick_target(sim_flight) == "5ab737"
    given = climb_segment(sim_flight, "5ab737", segment=SegmentWindow(10, 40, relative=True))
    first = float(sim_flight.track("5ab737")["timestamp"].min())
    assert (given.t0, given.t1) == (first + 10, first + 40)
    absolute = climb_segment(sim_flight, "5ab737", segment=(first + 10, first + 40))
    assert (absolute.t0, absolute.t1) == (given.t0, given.t1)
    with pytest.raises(NotApplicable, match="segment 10,40 holds fewer than 2 seconds"):
        climb_segment(sim_flight, "5ab737", segment=(10, 40))  # unix 10 s: not in the file


def test_level_flight_not_applicable(tmp_path) -> None:
    path = tmp_path / "level.csv"
    simulate_climb("A320", 65000.0, 0.98, climb_rate_fpm=0.0, duration_s=90).to_csv(
        path, index=False)
    flight = load_flight(path)
    with pytest.raises(NotApplicable, match="no straight climb"):
        climb_segment(flight, flight.aircraft[0])
    with pytest.raises(NotApplicable, match="no aircraft has a straight climb"):
        estimate_mass(flight, particles=1000)


class _FakeProfile:
    def __init__(self) -> None:
        self.calls = 0

    def vector_for(self, t: np.ndarray, alt_ft: np.ndarray, east_m: np.ndarray,
                   north_m: np.ndarray):
        self.calls += 1
        assert np.shape(east_m) == np.shape(north_m) == np.shape(t)
        n = np.size(t)
        return np.full(n, 5.0), np.full(n, -3.0), np.full(n, 4.0), np.full(n, 9.0)


def test_wind_profile_fills_missing_wind(tmp_path) -> None:
    frame = simulate_climb("B737", 60000.0, 0.96, seed=3, duration_s=80)
    frame = frame.drop(columns=["tas", "heading", "wind_speed", "wind_direction"])
    path = tmp_path / "adsb_only.csv"
    frame.to_csv(path, index=False)
    prof = _FakeProfile()
    seg = climb_segment(load_flight(path), "5ab737", wind_profile=prof)
    assert prof.calls == 1 and seg.wind_source == "wind profile"
    obs = seg.observations[0]
    assert (obs.vwx_ms, obs.vwy_ms) == (5.0, -3.0)
    assert obs.extra_var[6:] == (4.0, 9.0)  # σ_vw² is added to these by the filter
    no_wind = climb_segment(load_flight(path), "5ab737")
    assert no_wind.wind_source == "none" and np.isnan(no_wind.observations[0].vwx_ms)
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=2_000)
    assert len(list(run_mass_filter(no_wind.observations[:5], p, seed=0))) == 5


def test_simulator_refuses_what_the_aircraft_cannot_be() -> None:
    with pytest.raises(ParameterError):
        simulate_climb("B737", 90000.0, 0.96)  # above MTOW
    with pytest.raises(ParameterError):
        simulate_climb("B737", 40000.0, 0.5)  # below η_min (eq. 27)


def _cloud(n: int, rng: np.random.Generator):
    from core.mass.dynamics import PointMassState

    m = rng.normal(55_000.0, 2_000.0, n).astype(np.float32)
    eta = (0.95 + 1e-6 * (m - 55_000.0) + rng.normal(0, 0.005, n)).astype(np.float32)
    z = np.zeros(n, dtype=np.float32)
    v = np.full(n, 100.0, dtype=np.float32)
    return PointMassState(mass_kg=m, eta=eta, x_m=z, y_m=z, z_m=z + 3000, vax_ms=v,
                          vay_ms=z, vz_ms=z, vwx_ms=z, vwy_ms=z)


def test_liu_west_kernel_keeps_mean_and_covariance() -> None:
    """Liu & West: a θ + (1 − a) θ̄ + N(0, h² V) keeps θ̄ and V (property that must hold)."""
    from core.mass.filter import _kernel
    from core.mass.filter import gaussian as std_normal

    rng = np.random.default_rng(5)
    n = 400_000
    cloud = _cloud(n, rng)
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=n, kernel="liu-west",
                     sigma_kernel_psi_deg=0.0)
    moved = _kernel(cloud, p, std_normal(rng, 3 * n))
    before = np.cov(cloud.mass_kg.astype(float), cloud.eta.astype(float))
    after = np.cov(moved.mass_kg.astype(float), moved.eta.astype(float))
    assert moved.mass_kg.mean() == pytest.approx(cloud.mass_kg.mean(), abs=10.0)
    assert moved.eta.mean() == pytest.approx(cloud.eta.mean(), abs=1e-4)
    assert np.allclose(after, before, rtol=0.02)
    # each particle moved by (a − 1)(θ − θ̄) + h ε: std σ √(2 − 2a) for a = (3δ−1)/(2δ)
    a = (3 * 0.8 - 1) / (2 * 0.8)
    shift = (moved.mass_kg - cloud.mass_kg).astype(float)
    assert shift.std() == pytest.approx(2000.0 * np.sqrt(2 - 2 * a), rel=0.05)
    paper = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=n, kernel="paper",
                         sigma_kernel_psi_deg=0.0)
    walked = _kernel(cloud, paper, std_normal(rng, 3 * n))  # eq. 40: σ_m = 0.004 (MTOW−OEW)
    assert (walked.mass_kg - cloud.mass_kg).std() == pytest.approx(paper.kernel_m, rel=0.02)


def test_resample_below_carries_weights(sim_obs) -> None:
    """ESS-threshold resampling: no resampling → identity ancestors and carried log-weights."""
    p = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=4_000,
                     resample_below=1e-9)
    rng = np.random.default_rng(3)
    st = initialise(sim_obs[0], p, rng)
    st1, s1 = step(st, sim_obs[1], p, rng)
    assert not s1.extra["resampled"] and st1.log_weights is not None
    assert np.array_equal(s1.ancestors, s1.display_index)
    assert np.exp(st1.log_weights).sum() == pytest.approx(1.0, abs=1e-9)
    st2, _ = step(st1, sim_obs[2], p, rng)
    assert np.exp(st2.log_weights).sum() == pytest.approx(1.0, abs=1e-9)
    always = FilterParams(perf=B737, noise=NOISE_MODELS["n2"], particles=4_000)
    st3, s3 = step(st, sim_obs[1], always, rng)
    assert s3.extra["resampled"] and st3.log_weights is None


def test_wind_source_is_chosen_per_second_within_the_segment() -> None:
    """A gap in the air vector is filled by the next source, and the label counts seconds."""
    from core.mass.segment import wind_source

    assert wind_source(np.array([1, 1, 3, 1])) == "air vector + wind profile"
    assert wind_source(np.array([3, 3, 2])) == "wind profile + reported wind"
    assert wind_source(np.zeros(3, dtype=np.int8)) == "none"
