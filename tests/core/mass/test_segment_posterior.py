"""The segment posterior: its EKF against filterpy, its evidence against the particle filter's,
its prior against the filter's initialisation, and its answer against simulated truth."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from core.mass import ekf_compiled, initialise, prepare_mass_run, step
from core.mass.dynamics import PointMassState, propagate
from core.mass.segment_posterior import (
    OBSERVE,
    log_likelihood,
    prior_density,
    ridge_centre,
    segment_posterior,
)
from scripts.evaluate_mass import SIM_CASES, simulate_case

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo


def _case(name: str, thrust_error: float = 0.02, particles: int = 1000):
    case = next(c for c in SIM_CASES if c.name == name)
    run = prepare_mass_run(simulate_case(case), particles=particles, thrust_error=thrust_error,
                           segment_choice=case.choices[0])
    return run.segment.observations, run.params, float(run.segment.truth_mass_kg)


@pytest.fixture(scope="module")
def b737():
    return _case("B737 290 kt CAS hold, ISA, NAC")


def _filterpy_log_likelihood(obs, params, masses: np.ndarray, e: float) -> float:
    """filterpy's Kalman filter, fed f(x) from the filter's own propagate() (no noise) at the
    mass ``masses[i - 1]`` for the step to observation i, and a central-difference Jacobian."""
    y0 = obs[0].vector
    var0 = params.noise.sigmas ** 2
    kf = KalmanFilter(dim_x=8, dim_z=8)
    kf.x = np.array([0.0, 0.0, y0[2], y0[3] - y0[6], y0[4] - y0[7], y0[5], y0[6], y0[7]])
    p0 = np.diag(var0)
    p0[3, 3] += var0[6]
    p0[4, 4] += var0[7]
    p0[3, 6] = p0[6, 3] = -var0[6]
    p0[4, 7] = p0[7, 4] = -var0[7]
    kf.P = p0

    def f(x: np.ndarray, dt: float, cond, m: float) -> np.ndarray:
        st = PointMassState(*(np.array([v]) for v in (m, e, *x)))
        nx = propagate(st, params.perf, params.ar, dt, cond=cond)
        return np.array([float(getattr(nx, k)[0]) for k in (
            "x_m", "y_m", "z_m", "vax_ms", "vay_ms", "vz_ms", "vwx_ms", "vwy_ms")])

    total, t_prev = 0.0, obs[0].t
    psi = np.deg2rad(params.sigma_kernel_psi_deg)
    for i, o in enumerate(obs[1:], start=1):
        dt, t_prev = o.t - t_prev, o.t
        cond, m = params.conditions(o), float(masses[i - 1])
        jac = np.empty((8, 8))
        for k in range(8):
            h = 1e-4 * max(1.0, abs(kf.x[k]))
            up, down = kf.x.copy(), kf.x.copy()
            up[k] += h
            down[k] -= h
            jac[:, k] = (f(up, dt, cond, m) - f(down, dt, cond, m)) / (2 * h)
        fx = f(kf.x, dt, cond, m)
        q = np.diag([0, 0, 0, 0, 0, params.ar.sigma_vz ** 2, params.ar.sigma_wx ** 2,
                     params.ar.sigma_wy ** 2]) * dt
        g = np.array([fx[4], -fx[3]])
        q[3:5, 3:5] += psi ** 2 * np.outer(g, g)
        kf.predict(F=jac, Q=q)
        kf.x = fx
        y = o.vector - np.array([obs[0].x_m, obs[0].y_m, 0, 0, 0, 0, 0, 0])
        kf.update(y, R=np.diag(params.noise.sigmas ** 2), H=OBSERVE)
        total += float(kf.log_likelihood)
    return total


def test_ekf_log_likelihood_equals_filterpy_with_an_independent_jacobian(b737) -> None:
    """The module's EKF gives filterpy's log-likelihood (constant mass)."""
    obs, params, truth = b737
    obs = obs[:40]
    m, e = truth, ridge_centre(obs, params, truth)
    ours = float(log_likelihood(obs, params, np.array([m]), np.array([e]))[0])
    assert ours == pytest.approx(_filterpy_log_likelihood(obs, params, np.full(40, m), e),
                                 abs=0.05)


def test_ekf_fuel_burnt_flies_each_step_at_the_lighter_mass(b737) -> None:
    """With fuel burnt per observation, each step flies at m minus its fuel, as filterpy fed
    the same masses; the fuel (exaggerated to 150 kg/s) changes the answer by far more than
    the tolerance, and a constant fuel F is the mass m − F."""
    obs, params, truth = b737
    obs = obs[:40]
    e = ridge_centre(obs, params, truth)
    fuel = 150.0 * np.arange(40)
    ours = float(log_likelihood(obs, params, np.array([truth]), np.array([e]), fuel)[0])
    assert ours == pytest.approx(_filterpy_log_likelihood(obs, params, truth - fuel, e),
                                 abs=0.05)
    constant = float(log_likelihood(obs, params, np.array([truth]), np.array([e]))[0])
    assert abs(ours - constant) > 1.0
    shifted = log_likelihood(obs, params, np.array([truth, truth]), np.array([e, e]),
                             np.full((2, 40), 500.0))
    lighter = log_likelihood(obs, params, np.array([truth - 500.0]), np.array([e]))
    assert shifted == pytest.approx(np.repeat(lighter, 2), abs=1e-9)


def test_ekf_evidence_ratios_agree_with_the_particle_filters() -> None:
    """Between a light node on the ridge and one at the truth, the EKF's log-likelihood ratio
    is the particle filter's (m and η held fixed, 20k particles) to about its Monte-Carlo
    error; a node off the ridge is far worse in both (there the particle filter's estimate of
    so poor a fit runs low, as few particles reach the likelihood: only the sign is compared).
    The particle filter's ratio is a draw: measured over seeds 0–19 with numpy's default and its
    baseline SIMD kernels, d_pf[0] −27.0 to −18.5 (mean −23, σ 2.3; the EKF's −22.8), d_pf[2]
    below −220; the tolerance leaves at least 3.4 of those σ on either side."""
    obs, params, truth = _case("B737 1500 ft/min, ISA, NAC")
    fixed = replace(params, particles=20_000, kernel="paper", sigma_kernel_mass_kg=1e-6,
                    sigma_kernel_eta=0.0, thrust_error=0.4)
    light = params.perf.oew_kg + 0.4 * (truth - params.perf.oew_kg)
    nodes = [(light, ridge_centre(obs, params, light)), (truth, ridge_centre(obs, params, truth)),
             (truth, ridge_centre(obs, params, truth) + 0.03)]
    ekf = log_likelihood(obs, params, np.array([n[0] for n in nodes]),
                         np.array([n[1] for n in nodes]))

    def pf(mass: float, eta: float) -> float:
        rng = np.random.default_rng(3)
        state = initialise(obs[0], fixed, rng)
        n = fixed.particles
        state = replace(state, particles=state.particles.replace(
            mass_kg=np.full(n, mass, np.float32), eta=np.full(n, eta, np.float32)))
        total = 0.0
        for o in obs[1:]:
            state, snap = step(state, o, fixed, rng)
            total += snap.consistency.log_evidence
        return total

    ref = np.array([pf(*n) for n in nodes])
    d_ekf, d_pf = ekf - ekf[1], ref - ref[1]
    assert d_ekf[0] < -5 and d_pf[0] < -5, (d_ekf, d_pf)  # this climb says "not that light"
    assert abs(d_ekf[0] - d_pf[0]) <= 0.25 * abs(d_pf[0]) + 4.0, (d_ekf, d_pf)
    assert d_ekf[2] < -50 and d_pf[2] < -50, (d_ekf, d_pf)  # off the ridge by 0.03 in η


@pytest.mark.parametrize("thrust_error,takeoff", [(0.0, False), (0.02, False), (0.1, False),
                                                  (0.1, True)])
def test_prior_is_a_density_in_eta_at_every_mass(b737, thrust_error: float,
                                                  takeoff: bool) -> None:
    """∫ π(η | m) dη = 1, and its mean is that of the filter's own draws (initialise)."""
    _, params, _ = b737
    params = replace(params, thrust_error=thrust_error, takeoff_thrust=takeoff,
                     takeoff_eta_floor=0.75 if takeoff else None, particles=200_000)
    eta = np.linspace(0.5, 1.5, 40_001)
    de = eta[1] - eta[0]
    draws = initialise(_first_obs(b737), params, np.random.default_rng(0)).particles
    for frac in (0.1, 0.5, 0.9):
        m = params.perf.oew_kg + frac * (params.perf.mtow_kg - params.perf.oew_kg)
        dens = prior_density(np.full(eta.size, m), eta, params)
        assert dens.sum() * de == pytest.approx(1.0, abs=0.02)
        near = np.abs(draws.mass_kg - m) < 0.01 * (params.perf.mtow_kg - params.perf.oew_kg)
        mean = float((dens * eta).sum() / dens.sum())
        assert mean == pytest.approx(float(draws.eta[near].mean()), abs=0.004)


def _first_obs(case):
    return case[0][0]


def test_posterior_covers_simulated_truth_and_is_finite_with_gaps(b737) -> None:
    obs, params, truth = b737
    post = segment_posterior(obs, params)
    assert post.weights.sum() == pytest.approx(1.0)
    assert abs(post.mass_kg - truth) <= 2 * post.mass_std_kg
    assert 0.01 * truth < post.mass_std_kg < 0.1 * truth
    # the fine pass holds the likelihood: its edges are far below each mass's maximum
    ll = post.log_likelihood
    assert (np.maximum(ll[:, 0], ll[:, -1]) < ll.max(axis=1) - 10).all()
    gappy = [o if i % 7 else replace(o, vgx_ms=np.nan, vgy_ms=np.nan, z_m=np.nan)
             for i, o in enumerate(obs)]
    gappy[0] = obs[0]
    again = segment_posterior(gappy, params)
    assert np.isfinite(again.mass_kg) and abs(again.mass_kg - truth) <= 2 * again.mass_std_kg


def test_c550_posterior_is_where_the_data_put_it_not_where_the_kernel_drifts() -> None:
    """The C550 climb flown at η 0.98 with NAC: the posterior lands within 3 % of the truth and
    its η near 0.98, where the particle filter's kernel drifts to ~0.955 (docs/models/mass.md)."""
    obs, params, truth = _case("C550 2000 ft/min, ISA, NAC")
    post = segment_posterior(obs, params)
    assert abs(post.mass_kg / truth - 1) < 0.03
    assert abs(post.eta_mean - 0.98) < 0.015


def test_the_one_at_a_time_update_is_filterpys_joint_update() -> None:
    """The EKF's update, a component at a time, against filterpy's update of all observed
    components at once (H with ṽ_g = v_a + v_w), node by node: state, covariance, likelihood."""
    from filterpy.kalman import KalmanFilter

    from core.mass.segment_posterior import OBSERVE, update

    rng = np.random.default_rng(5)
    nodes = 4
    a = rng.normal(size=(nodes, 8, 8))
    p = a @ a.transpose(0, 2, 1) + 0.5 * np.eye(8)
    x = rng.normal(size=(nodes, 8))
    y = rng.normal(size=8)
    y[[1, 6]] = np.nan  # not observed this second
    r = rng.uniform(0.5, 2.0, 8)
    new_x, new_p, ll = update(x.copy(), p.copy(), y, r)
    seen = np.isfinite(y)
    for g in range(nodes):
        kf = KalmanFilter(dim_x=8, dim_z=int(seen.sum()))
        kf.x, kf.P = x[g].reshape(8, 1).copy(), p[g].copy()
        kf.H, kf.R = OBSERVE[seen], np.diag(r[seen])
        kf.update(y[seen].reshape(-1, 1))
        np.testing.assert_allclose(new_x[g], kf.x.ravel(), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(new_p[g], kf.P, rtol=1e-9, atol=1e-12)
        assert ll[g] == pytest.approx(kf.log_likelihood, rel=1e-10)


@pytest.mark.skipif(not ekf_compiled.AVAILABLE, reason="numba not installed")
def test_the_compiled_ekf_arithmetic_is_numpys(b737) -> None:
    """The compiled time update (over J's nonzero entries, P's upper triangle) and measurement
    update, node-last, against numpy's products and ``update``; and a whole segment's
    log-likelihood on either path."""
    from core.mass.segment_posterior import OBSERVED_STATES, update

    rng = np.random.default_rng(6)
    nodes = 37
    a = rng.normal(size=(nodes, 8, 8))
    p = a @ a.transpose(0, 2, 1) + 0.5 * np.eye(8)
    jac = rng.normal(size=(nodes, 8, 8)) * (rng.random((8, 8)) < 0.4)  # structural zeros
    q_diag, g, q_psi = rng.uniform(0.0, 1.0, 8), rng.normal(size=(nodes, 2)), 0.3
    q = np.zeros((nodes, 8, 8))
    q[:, np.arange(8), np.arange(8)] = q_diag
    q[:, 3:5, 3:5] += q_psi * g[:, :, None] * g[:, None, :]
    expected = jac @ p @ jac.transpose(0, 2, 1) + q
    last = ekf_compiled.predict(np.ascontiguousarray(p.transpose(1, 2, 0)),
                                jac.transpose(1, 2, 0), q_diag, g.T, q_psi)
    np.testing.assert_allclose(last.transpose(2, 0, 1), expected, rtol=1e-12, atol=1e-12)
    x = rng.normal(size=(nodes, 8))
    y = rng.normal(size=8)
    y[[2, 7]] = np.nan
    r = rng.uniform(0.5, 2.0, 8)
    ref_x, ref_p, ref_ll = update(x.copy(), p.copy(), y, r)
    xt, pt = np.ascontiguousarray(x.T), np.ascontiguousarray(p.transpose(1, 2, 0))
    ll = ekf_compiled.update(xt, pt, y, r, OBSERVED_STATES)
    np.testing.assert_allclose(xt.T, ref_x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pt.transpose(2, 0, 1), ref_p, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(ll, ref_ll, rtol=1e-12)
    obs, params, truth = b737
    masses = np.linspace(0.9, 1.1, 15) * truth
    eta = np.full(15, ridge_centre(obs, params, truth))
    fast = log_likelihood(obs, params, masses, eta)
    slow = log_likelihood(obs, replace(params, compiled=False), masses, eta)
    assert np.ptp(slow) > 10.0  # the nodes differ: a real comparison
    np.testing.assert_allclose(fast, slow, rtol=1e-9)
