"""exp in float32 arithmetic (core.mass.exp32): accurate, and the same bits compiled."""

from __future__ import annotations

import numpy as np
import pytest

from core.mass import exp32

F32 = np.float32


def _grid() -> np.ndarray:
    """Every float32 in [−2, 2] at a 2⁻¹⁴ step and 2²¹ random ones over [−87, 88]."""
    rng = np.random.default_rng(0)
    return np.concatenate([np.arange(-2.0, 2.0, 2.0 ** -14),
                           rng.uniform(-87.0, 88.0, 1 << 21)]).astype(F32)


def test_within_two_ulps_of_exp() -> None:
    x = _grid()
    got = exp32.exp32(x).astype(np.float64)
    want = np.exp(x.astype(np.float64))
    ulp = np.spacing(want.astype(F32)).astype(np.float64)
    assert np.max(np.abs(got - want) / ulp) <= 2.0


def test_underflow_and_special_values() -> None:
    x = np.array([-np.inf, -1e30, -87.01, -87.0, 0.0], dtype=F32)
    got = exp32.exp32(x)
    assert list(got[:3]) == [0.0, 0.0, 0.0]
    assert got[3] == pytest.approx(np.exp(-87.0), rel=3e-7) and got[3] > 0.0
    assert got[4] == 1.0


@pytest.mark.skipif(exp32.numba is None, reason="numba is not installed")
def test_compiled_exp_gives_the_same_bits() -> None:
    x = _grid()
    x = x[x >= exp32.EXP_MIN]
    p, k = exp32.exp_reduced(x)
    np.testing.assert_array_equal(exp32.compiled_exp(x).view(np.uint32),
                                  (p * exp32.pow2(k)).view(np.uint32))
