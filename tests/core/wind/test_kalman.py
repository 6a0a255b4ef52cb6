"""The wind-profile Kalman filter against filterpy, the paper's example and properties."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter
from hypothesis import given, settings
from hypothesis import strategies as st

from core.vectors import wrap_deg
from core.wind.bins import AltitudeBins
from core.wind.kalman import WindFilterParams, WindFilterRun, power_law


def _random_sequence(rng: np.random.Generator, bins: AltitudeBins, seconds: int):
    """Observations on random seconds (0-4 per second, many seconds empty)."""
    t, alt, y, d = [], [], [], []
    for k in range(seconds):
        for _ in range(rng.choice([0, 0, 0, 1, 2, 3, 4])):
            t.append(1000.0 + k + rng.uniform(0, 0.999))
            alt.append(rng.uniform(0, bins.altitude_ft[-1]))
            y.append(rng.normal(10, 5))
            d.append(rng.uniform(0, 30))
    order = np.argsort(t, kind="stable")
    return tuple(np.asarray(a)[order] for a in (t, alt, y, d))


def _filterpy_loop(bins, params, t, alt, y, d, x0, t0):
    """filterpy's KalmanFilter stepping each second: predict with F = I and Q, update with H = C."""
    n = bins.n
    kf = KalmanFilter(dim_x=n, dim_z=1)
    kf.x = x0.reshape(n, 1).copy()
    kf.P = np.eye(n) * params.p0
    kf.F = np.eye(n)
    kf.Q = np.eye(n) * params.q
    k_obs = np.floor(t - t0).astype(int)
    out, terms = [], {}
    for k in range(k_obs[-1] + 1):
        kf.predict()
        sel = k_obs == k
        if sel.any():
            H = bins.c_matrix(alt[sel])
            R = np.diag(params.r_alt + params.alpha * d[sel])
            kf.update(y[sel].reshape(-1, 1), R=R, H=H)
            terms[k] = (kf.S.copy(), kf.K.copy(), kf.y.ravel().copy())
        out.append((kf.x.ravel().copy(), kf.P.copy()))
    _filterpy_loop.terms = terms  # type: ignore[attr-defined]
    return out


@pytest.mark.parametrize("seed", range(6))
def test_equals_filterpy_on_random_sequences(seed):
    rng = np.random.default_rng(seed)
    bins = AltitudeBins(500.0, float(rng.choice([5000.0, 10000.0])))
    params = WindFilterParams(r_alt=rng.uniform(1, 10), alpha=rng.uniform(0, 1),
                              q=rng.uniform(0.001, 0.1), p0=rng.uniform(10, 200))
    t, alt, y, d = _random_sequence(rng, bins, 120)
    x0 = power_law(bins.altitude_ft, 8.0, 1500.0)
    run = WindFilterRun(bins, params, t, alt, y, d, x0, t0=1000.0)
    expected = _filterpy_loop(bins, params, t, alt, y, d, x0, 1000.0)
    assert run.n_steps == len(expected)
    # the one-pass readers give what a snapshot replayed from its checkpoint gives
    every = list(run.snapshots())
    updates = {snap.k: snap for snap in run.update_snapshots()}
    assert len(every) == run.n_steps and sorted(updates) == run.k_steps.tolist()
    for k in (0, 31, 32, 33, len(expected) // 2, len(expected) - 1):
        one = run.snapshot(k)
        for other in (every[k], updates.get(k, every[k])):
            for name in ("x", "P", "P_prior", "S", "K", "e", "y_hat", "C"):
                np.testing.assert_array_equal(getattr(other, name), getattr(one, name))
    for k, (x_ref, P_ref) in enumerate(expected):
        snap = run.snapshot(k)
        np.testing.assert_allclose(snap.x, x_ref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(snap.P, P_ref, rtol=0, atol=1e-9)
        if k in _filterpy_loop.terms:  # S, K and e of eq. (9), (13), (14), rebuilt on request
            S_ref, K_ref, e_ref = _filterpy_loop.terms[k]
            np.testing.assert_allclose(snap.S, S_ref, rtol=1e-10, atol=1e-9)
            np.testing.assert_allclose(snap.K, K_ref, rtol=1e-8, atol=1e-9)
            np.testing.assert_allclose(snap.e, e_ref, rtol=0, atol=1e-9)
        else:
            assert snap.S.shape == (0, 0)
        x_fast, var_fast = run.state_at(k)
        np.testing.assert_allclose(x_fast, x_ref, atol=1e-9)
        np.testing.assert_allclose(var_fast, np.diag(P_ref), atol=1e-9)


def test_paper_example_1700_ft():
    """Eq. (7): an observation at 1700 ft weighs 0.6 on 1500 ft and 0.4 on 2000 ft."""
    bins = AltitudeBins(500.0, 10000.0)
    c = bins.c_matrix([1700.0])
    assert c.shape == (1, 21)
    expected = np.zeros(21)
    expected[3], expected[4] = 0.6, 0.4
    np.testing.assert_allclose(c[0], expected, atol=1e-12)
    # and the update of eq. (8)-(16) by hand, one observation, P = p I, R = r_alt + α d
    p, r_alt, alpha, d = 4.0, 2.0, 0.5, 3.2
    run = WindFilterRun(bins, WindFilterParams(r_alt=r_alt, alpha=alpha, q=0.0, p0=p),
                        np.array([0.5]), np.array([1700.0]), np.array([13.0]), np.array([d]),
                        np.full(21, 10.0), t0=0.0)
    res = run.snapshot(0)
    s = 0.6**2 * p + 0.4**2 * p + r_alt + alpha * d  # eq. (13)
    assert res.R[0] == pytest.approx(r_alt + alpha * d)  # eq. (11)
    assert res.S[0, 0] == pytest.approx(s)
    assert res.y_hat[0] == pytest.approx(10.0) and res.e[0] == pytest.approx(3.0)
    k15, k20 = 0.6 * p / s, 0.4 * p / s  # eq. (14)
    assert res.K[3, 0] == pytest.approx(k15) and res.K[4, 0] == pytest.approx(k20)
    assert res.x[3] == pytest.approx(10 + 3 * k15) and res.x[4] == pytest.approx(10 + 3 * k20)
    assert np.count_nonzero(np.abs(res.x - 10.0) > 1e-12) == 2  # only the two bins (Fig. 5)
    assert res.P[3, 3] == pytest.approx(p - k15 * 0.6 * p)  # eq. (16)
    assert res.P[3, 4] == pytest.approx(-k15 * 0.4 * p)


def test_power_law_through_first_observation():
    alts = np.array([0.0, 500.0, 1000.0, 4000.0])
    v = power_law(alts, 12.0, 1000.0)
    np.testing.assert_allclose(v, [0.0, 12 * 0.5 ** (1 / 7), 12.0, 12 * 4 ** (1 / 7)])


def test_p_only_grows_without_data():
    bins = AltitudeBins(500.0, 3000.0)
    params = WindFilterParams(q=0.05)
    t = np.array([0.2, 0.5, 30.1])
    run = WindFilterRun(bins, params, t, np.array([700.0, 1200, 2900]), np.array([5.0, 6, 9]),
                        np.zeros(3), np.zeros(bins.n), t0=0.0)
    for k in range(1, 30):
        before, now = run.snapshot(k - 1), run.snapshot(k)
        assert now.obs.size == 0
        np.testing.assert_array_equal(now.x, before.x)
        np.testing.assert_allclose(now.P - before.P, np.eye(bins.n) * params.q, atol=1e-12)
    assert np.all(np.diag(run.snapshot(30).P) <= np.diag(run.snapshot(29).P) + params.q)


def test_direction_innovation_wraps():
    """A 10° report against a 350° estimate is a +20° innovation, not -340°."""
    bins = AltitudeBins(500.0, 2000.0)
    params = WindFilterParams(r_alt=1.0, alpha=0.0, q=0.0, p0=1.0, wrap=True)
    run = WindFilterRun(bins, params, np.array([0.0]), np.array([1000.0]), np.array([10.0]),
                        np.zeros(1), np.full(bins.n, 350.0), t0=0.0)
    snap = run.snapshot(0)
    assert snap.e[0] == pytest.approx(20.0)
    assert 350.0 < snap.x[2] < 370.0  # moved toward 10° through north
    assert snap.x[2] % 360 == pytest.approx(0.0, abs=1e-9)  # halfway: P = R
    np.testing.assert_allclose(wrap_deg(np.array([190.0, -190.0, 180.0])), [-170, 170, -180])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), q=st.floats(0.0, 1.0), p0=st.floats(0.01, 1e4),
       r_alt=st.floats(1e-3, 100.0), alpha=st.floats(0.0, 5.0))
def test_p_stays_symmetric_positive_definite(seed, q, p0, r_alt, alpha):
    rng = np.random.default_rng(seed)
    bins = AltitudeBins(500.0, 5000.0)
    t, alt, y, d = _random_sequence(rng, bins, 60)
    if len(t) == 0:
        return
    run = WindFilterRun(bins, WindFilterParams(r_alt, alpha, q, p0), t, alt, y, d,
                        np.zeros(bins.n))
    for k in range(run.n_steps):
        P = run.snapshot(k).P
        np.testing.assert_array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > 0



def test_joint_run_equals_separate_filters():
    """Speed and direction share K (variances in proportion): one pass equals two filters."""
    from core.wind.estimate import DIRECTION_SCALE
    from core.wind.kalman import JointRun

    rng = np.random.default_rng(11)
    bins = AltitudeBins(500.0, 6000.0)
    t, alt, y, d = _random_sequence(rng, bins, 200)
    direction = (y * 20.0) % 360.0  # spread over the whole circle, wraps happen
    speed_p = WindFilterParams(r_alt=4.0, alpha=0.5, q=0.01, p0=50.0)
    dir_p = speed_p.scaled(DIRECTION_SCALE, wrap=True)
    x0 = np.column_stack([np.full(bins.n, 8.0), np.full(bins.n, 200.0)])
    joint = JointRun(bins, speed_p, t, alt, np.column_stack([y, direction]), d, x0, 1000.0,
                     channels=((1.0, False), (DIRECTION_SCALE, True)))
    runs = WindFilterRun.channels_of(joint, [speed_p, dir_p])
    alone = [WindFilterRun(bins, speed_p, t, alt, y, d, x0[:, 0], 1000.0),
             WindFilterRun(bins, dir_p, t, alt, direction, d, x0[:, 1], 1000.0)]
    for k in range(0, runs[0].n_steps, 7):
        for shared, single in zip(runs, alone, strict=True):
            a, b = shared.snapshot(k), single.snapshot(k)
            np.testing.assert_allclose(a.x, b.x, atol=1e-9)
            np.testing.assert_allclose(a.P, b.P, atol=1e-9 * max(1.0, np.abs(b.P).max()))
            np.testing.assert_allclose(a.K, b.K, atol=1e-12)
            np.testing.assert_allclose(a.e, b.e, atol=1e-9)


def test_memory_grows_with_the_reports_not_their_square_per_second():
    # 4,000 reports: 400 a second for 10 s against 20 a second for 200 s. Keeping each
    # second's S (m × m) would cost 13 MB against 0.6 MB; the run keeps P per second only
    import tracemalloc

    rng = np.random.default_rng(1)
    bins = AltitudeBins(500.0, 10000.0)
    params = WindFilterParams(r_alt=4.0, alpha=0.2, q=0.01, p0=100.0)
    x0 = power_law(bins.altitude_ft, 8.0, 1500.0)
    peaks = {}
    for per_second in (20, 400):
        seconds = 4000 // per_second
        t = 1000.0 + np.repeat(np.arange(seconds), per_second) + 0.5
        alt = rng.uniform(0, 10000.0, t.size)
        y, d = rng.normal(10, 3, t.size), rng.uniform(0, 20, t.size)
        tracemalloc.start()
        run = WindFilterRun(bins, params, t, alt, y, d, x0, t0=1000.0)
        peaks[per_second] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert run.snapshot(seconds - 1).S.shape == (per_second, per_second)
    # the second of 400 reports needs its S (1.3 MB) while it is computed, not for ever
    assert peaks[400] < 1.5 * peaks[20] + (3 << 20), peaks


def test_a_run_keeps_x_and_the_variances_per_second_not_p():
    # one report a second for 5,000 s: P (21 × 22 floats) per second would be 18 MB
    import tracemalloc

    rng = np.random.default_rng(2)
    bins = AltitudeBins(500.0, 10000.0)
    params = WindFilterParams(r_alt=4.0, alpha=0.2, q=0.01, p0=100.0)
    seconds = 5_000
    t = 1000.0 + np.arange(seconds) + 0.5
    alt = rng.uniform(0, 10000.0, seconds)
    y, d = rng.normal(10, 3, seconds), rng.uniform(0, 20, seconds)
    x0 = power_law(bins.altitude_ft, 8.0, 1500.0)
    tracemalloc.start()
    run = WindFilterRun(bins, params, t, alt, y, d, x0, t0=1000.0)
    kept = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    assert kept < 0.25 * seconds * bins.n * (bins.n + 1) * 8
    # and any second is still there in full: the last one, replayed from its checkpoint
    last = run.snapshot(seconds - 1)
    x, var = run.state_at(seconds - 1)
    np.testing.assert_array_equal(last.x, x)
    np.testing.assert_array_equal(np.diag(last.P), var)


@pytest.mark.parametrize("keep", [True, False])
def test_the_compiled_pass_equals_the_numpy_pass(keep):
    """The compiled pass against the numpy and LAPACK steps it replaced (two channels, one
    wrapped; seconds of one to several reports): states, variances, innovations, NIS and
    log-likelihood, and a replayed step equals the stored one exactly."""
    from core.wind.kalman import JointRun

    rng = np.random.default_rng(5)
    bins = AltitudeBins(500.0, 8000.0)
    t, alt, y, d = _random_sequence(rng, bins, 900)
    Y = np.column_stack([y, (y * 25.0) % 360.0])
    X0 = np.column_stack([np.full(bins.n, 8.0), np.full(bins.n, 200.0)])
    p = WindFilterParams(r_alt=3.0, alpha=0.3, q=0.004, p0=80.0)
    kw = {"channels": ((1.0, False), (36.0, True)), "keep": keep}
    fast = JointRun(bins, p, t, alt, Y, d, X0, **kw)
    ref = JointRun(bins, p, t, alt, Y, d, X0, compiled=False, **kw)
    assert fast.compiled and not ref.compiled and int(fast.m_steps.max()) >= 3
    for name in ("x_steps", "var_steps", "nis", "log_lik"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=1e-10,
                                   atol=1e-10, err_msg=name)
    if keep:
        s = len(fast.k_steps) // 2
        _, after, _, _ = fast.replay(s)
        n = bins.n
        np.testing.assert_array_equal(-after[:, n:], fast.x_steps[s])
        np.testing.assert_array_equal(np.diagonal(after[:, :n]), fast.var_steps[s])
