"""NIS, χ² bounds and innovation log-likelihood of the wind filter.

Against a two-bin case worked by hand, against filterpy's ``log_likelihood`` and ``mahalanobis``,
and on simulated reports whose noise is known (the NIS mean is 1 only with the right R).
"""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from scipy.stats import chi2

from core.wind.bins import AltitudeBins
from core.wind.consistency import chi2_bounds
from core.wind.kalman import JointRun, WindFilterParams, WindFilterRun
from tests.core.wind.simulation import simulate_reports


def test_two_bins_by_hand():
    """Bins 0 and 500 ft, reports at 100 and 400 ft in one second, then one at 250 ft."""
    bins = AltitudeBins(500.0, 500.0)
    params = WindFilterParams(r_alt=1.0, alpha=0.5, q=0.25, p0=4.0)
    t = np.array([0.1, 0.7, 1.5])
    alt = np.array([100.0, 400.0, 250.0])
    y = np.array([12.0, 7.0, 9.0])
    d = np.array([0.0, 2.0, 1.0])
    run = WindFilterRun(bins, params, t, alt, y, d, np.array([10.0, 10.0]), t0=0.0)
    inn = run.innovations()
    # second 0: C = [[.8, .2], [.2, .8]], P = 4.25 I (P0 + Q), R = diag(1, 2), e = (2, -3)
    p = 4.25
    S = p * np.array([[0.68, 0.32], [0.32, 0.68]]) + np.diag([1.0, 2.0])
    det = S[0, 0] * S[1, 1] - S[0, 1] ** 2  # 3.89 · 4.89 − 1.36²
    nis0 = (S[1, 1] * 4 - 2 * S[0, 1] * 2 * (-3) + S[0, 0] * 9) / det
    assert det == pytest.approx(3.89 * 4.89 - 1.36**2)
    assert inn.m.tolist() == [2, 1]
    assert inn.nis[0] == pytest.approx(nis0, rel=1e-12)
    assert inn.log_lik[0] == pytest.approx(-0.5 * (nis0 + np.log(det) + 2 * np.log(2 * np.pi)),
                                           rel=1e-12)
    # second 1: one report at 250 ft (weights ½, ½) on the posterior of second 0, plus Q
    C0 = np.array([[0.8, 0.2], [0.2, 0.8]])
    K0 = p * C0.T @ np.linalg.inv(S)
    x1 = np.array([10.0, 10.0]) + K0 @ np.array([2.0, -3.0])
    P1 = (np.eye(2) - K0 @ C0) * p + np.eye(2) * 0.25
    c1 = np.array([0.5, 0.5])
    s1 = c1 @ P1 @ c1 + 1.0 + 0.5
    e1 = 9.0 - c1 @ x1
    assert inn.nis[1] == pytest.approx(e1**2 / s1, rel=1e-10)
    assert inn.log_lik[1] == pytest.approx(-0.5 * (e1**2 / s1 + np.log(2 * np.pi * s1)), rel=1e-10)
    # bounds: two-sided 95 % of χ² with 2 and 1 degrees of freedom
    assert inn.lower[0] == pytest.approx(chi2.ppf(0.025, 2))
    assert inn.upper[1] == pytest.approx(5.023886187314888)  # 2.2414², the 97.5 % point
    c = run.consistency()
    assert c.nis_mean == pytest.approx((nis0 / 2 + e1**2 / s1) / 2)
    assert c.log_likelihood == pytest.approx(inn.log_lik.sum())
    assert c.n_seconds == 2


@pytest.mark.parametrize("seed", range(3))
def test_equals_filterpy_log_likelihood(seed):
    rng = np.random.default_rng(seed)
    bins = AltitudeBins(500.0, 4000.0)
    params = WindFilterParams(r_alt=rng.uniform(1, 5), alpha=rng.uniform(0, 1),
                              q=rng.uniform(0.001, 0.05), p0=rng.uniform(5, 50))
    sim = simulate_reports(rng, bins, seconds=150, r_alt=2.0, alpha=0.3, q=0.01)
    run = WindFilterRun(bins, params, sim.t, sim.alt_ft, sim.y, sim.d_nm, sim.x0, t0=0.0)
    kf = KalmanFilter(dim_x=bins.n, dim_z=1)
    kf.x, kf.P = sim.x0.reshape(-1, 1).copy(), np.eye(bins.n) * params.p0
    kf.F, kf.Q = np.eye(bins.n), np.eye(bins.n) * params.q
    k_obs = np.floor(sim.t).astype(int)
    ll, nis = [], []
    for k in range(k_obs[-1] + 1):
        kf.predict()
        sel = k_obs == k
        if sel.any():
            kf.update(sim.y[sel].reshape(-1, 1), H=bins.c_matrix(sim.alt_ft[sel]),
                      R=np.diag(params.r_alt + params.alpha * sim.d_nm[sel]))
            ll.append(kf.log_likelihood)
            nis.append(kf.mahalanobis**2)
    inn = run.innovations()
    np.testing.assert_allclose(inn.log_lik, ll, rtol=1e-9)
    np.testing.assert_allclose(inn.nis, nis, rtol=1e-8)


def test_direction_channel_is_scaled_and_wrapped():
    """The shared-gain direction channel: its NIS uses c·S and the wrapped innovation."""
    bins = AltitudeBins(500.0, 2000.0)
    p = WindFilterParams(r_alt=2.0, alpha=0.0, q=0.0, p0=3.0)
    t, alt = np.array([0.2, 0.4]), np.array([600.0, 1300.0])
    Y = np.column_stack([[5.0, 6.0], [10.0, 350.0]])
    X0 = np.column_stack([np.full(bins.n, 5.0), np.full(bins.n, 355.0)])
    joint = JointRun(bins, p, t, alt, Y, np.zeros(2), X0, 0.0, channels=((1.0, False),
                                                                       (36.0, True)))
    C = bins.c_matrix(alt)
    S = 36.0 * (3.0 * C @ C.T + 2.0 * np.eye(2))
    e = np.array([15.0, -5.0])  # 10 − 355 wraps to +15
    assert joint.nis[0, 1] == pytest.approx(e @ np.linalg.solve(S, e))
    assert joint.log_lik[0, 1] == pytest.approx(
        -0.5 * (e @ np.linalg.solve(S, e) + np.log(np.linalg.det(2 * np.pi * S))))


def test_nis_is_one_with_the_true_noise_and_large_with_r_too_small():
    rng = np.random.default_rng(7)
    bins = AltitudeBins(500.0, 5000.0)
    sim = simulate_reports(rng, bins, seconds=2400, r_alt=2.25, alpha=0.2, q=0.004, p0=4.0)
    true = WindFilterParams(r_alt=2.25, alpha=0.2, q=0.004, p0=4.0)
    small = WindFilterParams(r_alt=2.25 / 6, alpha=0.2 / 6, q=0.004, p0=4.0)
    big = WindFilterParams(r_alt=2.25 * 6, alpha=0.2 * 6, q=0.004, p0=4.0)
    runs = {name: WindFilterRun(bins, p, sim.t, sim.alt_ft, sim.y, sim.d_nm, sim.x0, t0=0.0)
            for name, p in (("true", true), ("small", small), ("big", big))}
    c = {name: run.consistency() for name, run in runs.items()}
    assert c["true"].n_seconds > 1500
    assert c["true"].nis_mean == pytest.approx(1.0, abs=0.08)
    assert c["true"].nis_inside_95 == pytest.approx(0.95, abs=0.03)
    assert c["small"].nis_mean > 2.0 and c["small"].nis_inside_95 < 0.8
    assert c["big"].nis_mean < 0.5
    # the true settings are the most likely of the three
    assert c["true"].log_likelihood > max(c["small"].log_likelihood, c["big"].log_likelihood)


def test_chi2_bounds_cover_95_percent():
    rng = np.random.default_rng(3)
    m = rng.integers(1, 6, 20000)
    x = rng.chisquare(m)
    lo, hi = chi2_bounds(m)
    assert np.mean((x >= lo) & (x <= hi)) == pytest.approx(0.95, abs=0.01)


def test_running_means_over_a_window():
    bins = AltitudeBins(500.0, 500.0)
    t = np.array([0.5, 1.5, 2.5, 10.5])
    run = WindFilterRun(bins, WindFilterParams(), t, np.full(4, 250.0),
                        np.array([10.0, 12.0, 9.0, 11.0]), np.zeros(4), np.full(2, 10.0), t0=0.0)
    inn = run.innovations()
    mean, inside = inn.running(window_s=2.0)  # the seconds in (k − 2, k]
    ratio = inn.nis / inn.m
    np.testing.assert_allclose(mean, [ratio[0], ratio[:2].mean(), ratio[1:3].mean(), ratio[3]])
    np.testing.assert_allclose(inside, [float(inn.inside[0]), inn.inside[:2].mean(),
                                        inn.inside[1:3].mean(), float(inn.inside[3])])


def test_chi2_bounds_are_scipy_stats_own_numbers() -> None:
    """chi2_bounds computes chi2.ppf as scipy.stats does, without loading scipy.stats."""
    m = np.arange(0, 400)
    lo, hi = chi2_bounds(m)
    tail = (1.0 - 0.95) / 2.0
    np.testing.assert_array_equal(lo, chi2.ppf(tail, m))  # NaN at m = 0 on both sides
    np.testing.assert_array_equal(hi, chi2.ppf(1.0 - tail, m))
