"""Resampling schemes: unbiasedness, the count bounds theory gives, output contract, round-off."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.monte_carlo import residual_resample as filterpy_residual
from hypothesis import given, settings
from hypothesis import strategies as st

from core.errors import ParameterError
from core.resampling import (
    RESAMPLERS,
    effective_sample_size,
    normalise_log_weights,
    resample,
)

SCHEMES = sorted(RESAMPLERS)
PAPER_SCHEMES = ("residual", "systematic", "stratified", "multinomial")


def _weights(N: int, seed: int) -> np.ndarray:
    """Skewed weights with exact zeros, tiny values and a few particles holding several copies."""
    rng = np.random.default_rng(seed)
    w = rng.lognormal(0.0, 1.5, N)
    w[rng.choice(N, N // 8, replace=False)] = 0.0
    w[3] = 1e-12
    w /= w.sum()
    return w


def _counts(ancestors: np.ndarray, N: int) -> np.ndarray:
    return np.bincount(ancestors, minlength=N)


def _count_bounds(name: str, w: np.ndarray, n_draws_residual: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-particle copy-count bounds that theory gives for each scheme."""
    Nw = w.size * w
    lo, hi = np.floor(Nw), np.ceil(Nw)
    if name == "systematic":
        return lo, hi
    if name == "stratified":  # one uniform per stratum: may lose or gain one at each end
        return np.maximum(lo - 1, 0), hi + 1
    if name == "residual":
        return lo, lo + n_draws_residual
    if name == "residual-systematic":
        return lo, lo + 1
    return np.zeros_like(Nw), np.full_like(Nw, w.size)  # multinomial


def test_registry_has_the_four_schemes_of_the_issue():
    assert set(PAPER_SCHEMES) <= set(RESAMPLERS)


@pytest.mark.parametrize("name", SCHEMES)
def test_unbiased_mean_counts(name: str):
    """Mean copy count over many seeded draws is N·w_i, within 5 binomial standard errors."""
    N, D = 64, 3000
    w = _weights(N, seed=1)
    rng = np.random.default_rng(2)
    total = np.zeros(N)
    for _ in range(D):
        total += _counts(resample(name, w, rng), N)
    mean = total / D
    se = np.sqrt(N * w * (1.0 - w) / D)  # multinomial s.e.: an upper bound for all schemes here
    assert np.all(np.abs(mean - N * w) <= 5.0 * se + 1e-12), np.max(np.abs(mean - N * w) / se)


@pytest.mark.parametrize("name", SCHEMES)
def test_counts_within_theoretical_bounds(name: str):
    rng = np.random.default_rng(3)
    for seed in range(30):
        N = int(rng.integers(1, 300))
        w = _weights(N, seed) if N >= 8 else rng.dirichlet(np.ones(N))
        n_resid = N - int(np.floor(N * w).sum())
        lo, hi = _count_bounds(name, w, n_resid)
        c = _counts(resample(name, w, rng), N)
        assert c.sum() == N
        assert np.all(c >= lo) and np.all(c <= hi), (name, seed)


@pytest.mark.parametrize("name", SCHEMES)
def test_output_contract_at_scale(name: str):
    """int64, shape (N,), sorted, in [0, N), never a zero-weight particle; float32 works too."""
    N = 200_000
    w = _weights(N, seed=4)
    for weights in (w, w.astype(np.float32)):
        a = resample(name, weights, np.random.default_rng(5))
        assert a.dtype == np.int64 and a.shape == (N,)
        assert np.all(np.diff(a) >= 0)
        assert a[0] >= 0 and a[-1] < N
        assert np.all(weights[a] > 0)


@pytest.mark.parametrize("name", SCHEMES)
def test_float32_weights_unbiased_like_float64(name: str):
    """float32 input: the float64 cumulative sum keeps the same expected counts."""
    N, D = 32, 2000
    w = _weights(N, seed=6).astype(np.float32)
    w64 = w.astype(np.float64) / w.astype(np.float64).sum()
    rng = np.random.default_rng(7)
    total = np.zeros(N)
    for _ in range(D):
        total += _counts(resample(name, w, rng), N)
    se = np.sqrt(N * w64 * (1.0 - w64) / D)
    assert np.all(np.abs(total / D - N * w64) <= 5.0 * se + 1e-9)


@pytest.mark.parametrize("name", SCHEMES)
@pytest.mark.parametrize("hot", [0, 17, 99])
def test_degenerate_weights_give_one_ancestor(name: str, hot: int):
    w = np.zeros(100)
    w[hot] = 1.0
    a = resample(name, w, np.random.default_rng(8))
    assert np.array_equal(a, np.full(100, hot))


@pytest.mark.parametrize("name", ["residual", "residual-systematic", "systematic", "stratified"])
@pytest.mark.parametrize("N", [1, 3, 49, 1000, 12345])
def test_uniform_weights_keep_every_particle_once(name: str, N: int):
    """Uniform weights: each particle once. 49·(1/49) = 0.999...: the residual round-off guard."""
    w = np.full(N, 1.0 / N)
    assert np.array_equal(resample(name, w, np.random.default_rng(9)), np.arange(N))


def test_systematic_and_stratified_equal_inverse_cdf_definition():
    """The O(N) counting equals searchsorted(cumsum(w), u, 'right') with the same uniforms."""
    for seed in range(20):
        w = _weights(500, seed)
        c = np.cumsum(w)
        U = np.random.default_rng(seed).random()
        u_sys = (np.arange(500) + U) / 500
        got = resample("systematic", w, np.random.default_rng(seed))
        assert np.array_equal(got, np.searchsorted(c, u_sys, side="right"))
        Uk = np.random.default_rng(seed).random(501)[:500]
        u_str = (np.arange(500) + Uk) / 500
        got = resample("stratified", w, np.random.default_rng(seed))
        assert np.array_equal(got, np.searchsorted(c, u_str, side="right"))


def test_multinomial_matches_counts_distribution():
    """Per-particle counts of multinomial resampling are Binomial(N, w_i): check the variance."""
    N, D = 20, 4000
    w = _weights(N, seed=10)
    rng = np.random.default_rng(11)
    counts = np.array([_counts(resample("multinomial", w, rng), N) for _ in range(D)])
    var = N * w * (1 - w)
    big = var > 0.5
    # sample variance of a binomial: relative s.e. about sqrt(2/D) ≈ 2.2 %; allow 6 σ
    assert np.all(np.abs(counts.var(axis=0)[big] / var[big] - 1.0) < 6 * np.sqrt(2.0 / D))


def test_filterpy_residual_is_biased_where_ours_is_not():
    """filterpy #290: its residual uses w_i − ⌊N w_i⌋, so particles 2 and 3 (N·w = 0.4) vanish."""
    w = np.array([0.5, 0.3, 0.1, 0.1])
    N, D = 4, 4000
    np.random.seed(12)  # noqa: NPY002 - filterpy draws from the legacy global state
    theirs = sum(_counts(filterpy_residual(w), N) for _ in range(D)) / D
    rng = np.random.default_rng(12)
    ours = sum(_counts(resample("residual", w, rng), N) for _ in range(D)) / D
    se = np.sqrt(N * w * (1 - w) / D)
    assert np.all(np.abs(ours - N * w) <= 5 * se)
    assert np.any(np.abs(theirs - N * w) > 20 * se)
    assert theirs[2] == 0.0 and theirs[3] == 0.0  # 0.4 expected copies each, never drawn


@settings(max_examples=150, deadline=None)
@given(
    raw=st.lists(st.floats(min_value=0.0, max_value=1e6, allow_subnormal=False),
                 min_size=1, max_size=300).filter(lambda v: sum(v) > 0),
    seed=st.integers(0, 2**32 - 1),
    name=st.sampled_from(SCHEMES),
)
def test_property_random_weight_vectors(raw: list[float], seed: int, name: str):
    w = np.asarray(raw)
    w = w / w.sum()
    N = w.size
    a = resample(name, w, np.random.default_rng(seed))
    assert a.dtype == np.int64 and a.shape == (N,)
    assert np.all(np.diff(a) >= 0) and a.min() >= 0 and a.max() < N
    assert np.all(w[a] > 0)
    c = _counts(a, N)
    n_resid = N - int(np.floor(N * w).sum())
    lo, hi = _count_bounds(name, w, n_resid)
    # round-off: a count may differ from the exact-arithmetic bound where N·w_i is within
    # 1e-9 of an integer (residual's guard, float cumulative sums)
    Nw = N * w
    near = np.abs(Nw - np.round(Nw)) < 1e-9
    assert np.all((c >= lo) | near) and np.all((c <= hi) | near)


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ParameterError) as err:
        resample("bootstrap", np.ones(4) / 4, np.random.default_rng(0))
    message = str(err.value)
    assert "\n" not in message and "'bootstrap'" in message
    assert all(name in message for name in RESAMPLERS)


@pytest.mark.parametrize("bad", [np.array([0.5, -0.1, 0.6]), np.zeros(3),
                                 np.array([np.nan, 1.0]), np.ones((2, 2)) / 4, np.array([])])
@pytest.mark.parametrize("name", SCHEMES)
def test_invalid_weights_raise(bad: np.ndarray, name: str):
    with pytest.raises(ValueError):
        resample(name, bad, np.random.default_rng(0))


def test_effective_sample_size():
    assert effective_sample_size(np.full(1000, 1e-3)) == pytest.approx(1000.0)
    one_hot = np.zeros(1000)
    one_hot[5] = 1.0
    assert effective_sample_size(one_hot) == 1.0
    # hand-worked: w = (0.5, 0.25, 0.25) -> 1 / (0.25 + 0.0625 + 0.0625) = 8/3
    assert effective_sample_size(np.array([0.5, 0.25, 0.25])) == pytest.approx(8.0 / 3.0)


def test_normalise_log_weights_survives_underflow():
    logw = np.array([-1e5, -1e5 - 1.0, -1e5 - 2.0, -np.inf, -2e5])
    assert np.all(np.exp(logw) == 0.0)  # the linear form underflows completely
    w, log_z = normalise_log_weights(logw)
    assert w.dtype == np.float64 and w.sum() == pytest.approx(1.0, abs=1e-15)
    e = np.exp([0.0, -1.0, -2.0])  # hand-worked: the same shape shifted by 1e5
    assert np.allclose(w[:3], e / e.sum(), rtol=1e-14) and w[3] == 0.0 and w[4] == 0.0
    assert log_z == pytest.approx(-1e5 + np.log(e.sum()), rel=1e-15)


def test_normalise_log_weights_at_a_million_particles():
    rng = np.random.default_rng(13)
    logw = -0.5 * (rng.standard_normal(1_000_000) * 300.0) ** 2  # most terms below -745
    w, log_z = normalise_log_weights(logw)
    assert w.sum() == pytest.approx(1.0, abs=1e-12) and np.all(w >= 0)
    m = logw.max()
    assert log_z == pytest.approx(m + np.log(np.exp(logw - m).sum()), rel=1e-12)
    assert effective_sample_size(w) >= 1.0


def test_normalise_float32_log_weights_to_their_own_precision():
    """The filter's float32 log-weights take their exp in float32: each weight is the plain
    float64 formula's to the precision of its float32 log-weight, (|d| + 4) ε₃₂ with d the
    distance from the maximum, and exactly 0 only where that formula is below e⁻¹⁰³."""
    logw = (-0.5 * (np.random.default_rng(4).standard_normal(10_000) * 5.0) ** 2)
    logw = logw.astype(np.float32)
    w, log_z = normalise_log_weights(logw)
    lw = logw.astype(np.float64)
    d = lw - lw.max()
    e = np.exp(d)
    exact = e / e.sum()
    kept = d > -87.0
    assert kept.sum() > 9000 and (~kept).sum() > 50  # both regimes are in the test
    eps = float(np.finfo(np.float32).eps)
    assert np.all(np.abs(w[kept] / exact[kept] - 1.0) <= (np.abs(d[kept]) + 4.0) * eps)
    assert np.all(w[d < -104.0] == 0.0) and np.all(w[d > -103.0] > 0.0)
    assert w.dtype == np.float64 and w.sum() == pytest.approx(1.0, abs=1e-12)
    assert log_z == pytest.approx(lw.max() + np.log(e.sum()), abs=1e-6)
    w64, log_z64 = normalise_log_weights(lw)  # float64 input: the float64 formula, exactly
    np.testing.assert_array_equal(w64, exact)
    assert log_z64 == lw.max() + np.log(e.sum())


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.array([-np.inf, -np.inf]),
                                 np.array([np.inf, 0.0]), np.array([])])
def test_normalise_log_weights_rejects_bad_input(bad: np.ndarray):
    with pytest.raises(ValueError):
        normalise_log_weights(bad)


def test_same_seed_same_ancestors():
    w = _weights(10_000, seed=14)
    for name in SCHEMES:
        a = resample(name, w, np.random.default_rng(15))
        b = resample(name, w, np.random.default_rng(15))
        assert np.array_equal(a, b)


@pytest.mark.parametrize("name", ["residual", "residual-systematic"])
def test_residual_round_off_guard_falls_back_to_plain_floor(name: str, monkeypatch):
    """If the guard would make R negative (forced here with a huge ε), the plain floor is used."""
    import core.resampling as rs

    monkeypatch.setattr(rs, "_EPS", 0.1)
    w = _weights(50, seed=16)
    lo, hi = _count_bounds(name, w, 50 - int(np.floor(50 * w).sum()))
    c = _counts(resample(name, w, np.random.default_rng(17)), 50)
    assert c.sum() == 50 and np.all(c >= lo) and np.all(c <= hi)
