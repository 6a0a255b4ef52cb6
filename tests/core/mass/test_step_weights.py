"""The step's weights and summary (core.mass.step_weights) against numpy's."""

from __future__ import annotations

import numpy as np
import pytest

from core.mass import fused, step_weights
from core.mass.normals import CHUNK
from core.resampling import effective_sample_size, normalise_log_weights

F32 = np.float32
compiled = pytest.mark.skipif(step_weights.numba is None, reason="numba is not installed")


def _log_weights(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lw = (-rng.gamma(0.5, 60.0, n)).astype(F32)  # a step's spread: most far below the best
    lw[1::97] = -np.inf
    return lw


@compiled
@pytest.mark.parametrize("n", [1, 1000, 3 * CHUNK + 17])
def test_normalise_equals_numpy_to_float32_round_off(n: int) -> None:
    lw = _log_weights(n, n)
    w, log_sum = step_weights.normalise(lw)
    ref, ref_sum = normalise_log_weights(lw)
    assert w.dtype == np.float64 and w.sum() == pytest.approx(1.0, abs=1e-12)
    big = ref > 1e-30
    assert np.max(np.abs(w[big] / ref[big] - 1.0)) < 4e-7
    assert np.all(w[~big] < 1e-30) and np.all(w[np.isneginf(lw)] == 0.0)
    assert log_sum == pytest.approx(ref_sum, abs=1e-6)


@compiled
def test_normalise_cuts_weights_below_e_minus_87_to_zero() -> None:
    lw = np.array([0.0, -86.9, -87.1, -200.0, -np.inf], dtype=F32)
    w, _ = step_weights.normalise(lw)
    assert w[1] > 0.0 and list(w[2:]) == [0.0, 0.0, 0.0]


@compiled
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_normalise_refuses_what_numpy_refuses(bad: float) -> None:
    lw = np.zeros(10, dtype=F32)
    lw[3] = bad
    with pytest.raises(ValueError, match="finite maximum"):
        step_weights.normalise(lw)
    with pytest.raises(ValueError, match="finite maximum"):
        step_weights.normalise(np.full(5, -np.inf, dtype=F32))


def _cloud(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    w = rng.random(n) ** 8
    m = (61000.0 + 1500.0 * rng.standard_normal(n)).astype(F32)
    e = (0.93 + 0.02 * rng.standard_normal(n)).astype(F32)
    return w / w.sum(), m, e


@pytest.mark.parametrize("n", [1, 777, 2 * CHUNK + 3])
def test_cloud_moments_equal_numpy_and_the_definitions(n: int) -> None:
    w, m, e = _cloud(n, n)
    got = step_weights.cloud_moments(w, m, e)
    assert got == pytest.approx(step_weights.numpy_moments(w, m, e), rel=1e-9, abs=1e-9)
    mean = float(np.dot(w, m.astype(np.float64)))
    sd = float(np.sqrt(np.dot(w, (m.astype(np.float64) - mean) ** 2)))
    assert got[0] == pytest.approx(effective_sample_size(w), rel=1e-9)
    assert got[1:3] == pytest.approx((mean, sd), rel=1e-9, abs=1e-9)


def test_ess_of_equal_and_of_one_hot_weights() -> None:
    n = CHUNK + 5
    _, m, e = _cloud(n, 1)
    assert step_weights.cloud_moments(np.full(n, 1.0 / n), m, e)[0] == pytest.approx(n)
    one = np.zeros(n)
    one[123] = 1.0
    ess, mean, sd, _, _ = step_weights.cloud_moments(one, m, e)
    assert (ess, mean, sd) == (1.0, pytest.approx(float(m[123])), 0.0)


@compiled
@pytest.mark.skipif(not fused.AVAILABLE or fused.numba.config.NUMBA_NUM_THREADS < 2,
                    reason="one thread only")
def test_one_thread_or_two_the_same_bits() -> None:
    lw = _log_weights(4 * CHUNK + 1, 9)
    w, m, e = _cloud(lw.size, 9)
    before = fused.numba.get_num_threads()
    try:
        fused.numba.set_num_threads(1)
        one = step_weights.normalise(lw), step_weights.cloud_moments(w, m, e)
    finally:
        fused.numba.set_num_threads(before)
    two = step_weights.normalise(lw), step_weights.cloud_moments(w, m, e)
    np.testing.assert_array_equal(one[0][0], two[0][0])
    assert one[0][1] == two[0][1] and one[1] == two[1]
