"""After the pass: the step's weights from its log-weights, the ESS and the mean and σ of m
and η (line 14 and eq. 8 of Sun et al.).

Both filter steps, compiled and numpy, call these functions, so they weigh and report alike.
Compiled (numba) when available, on numba's threads chunk by chunk of ``normals.CHUNK``
particles, each chunk's float64 sums added in chunk order, so the numbers do not depend on
the number of threads:

- :func:`normalise`: w_i = exp(logw_i − max) / Σ_j exp(logw_j − max), the exp in float32
  arithmetic (``core.mass.exp32``: the same bits on every CPU, where numpy's SIMD exp is not),
  a weight below e⁻⁸⁷ of the largest 0 (numpy's exp: below e⁻¹⁰³, through float32's
  subnormals); without numba ``resampling.normalise_log_weights``;
- :func:`cloud_moments`: one pass of float64 sums of w, w², w (x − x₀) and w (x − x₀)², x₀ the
  first particle's (so the variance does not cancel); without numba the same sums by numpy
  (:func:`numpy_moments`), equal to round-off.

Tested against numpy in ``tests/core/mass/test_step_weights.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from core.mass.exp32 import EXP_MIN
from core.mass.fused import PARALLEL_LOCK
from core.mass.normals import CHUNK, SUB
from core.resampling import normalise_log_weights

try:  # optional: numpy_moments is the fallback
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None  # type: ignore[assignment]

Moments = tuple[float, float, float, float, float]  # ESS, m mean, m σ, η mean, η σ
_SUMS = 6  # Σw, Σw², Σw dm, Σw dm², Σw dη, Σw dη²


def _finish(s: np.ndarray) -> Moments:
    w, w2, am, bm, ae, be = (float(v) for v in s)
    mean_dm, mean_de = am / w, ae / w
    return (w * w / w2, mean_dm, float(np.sqrt(max(bm / w - mean_dm * mean_dm, 0.0))),
            mean_de, float(np.sqrt(max(be / w - mean_de * mean_de, 0.0))))


def _shifted(moments: Moments, m0: float, e0: float) -> Moments:
    ess, dm, sm, de, se = moments
    return ess, m0 + dm, sm, e0 + de, se


def numpy_moments(w: np.ndarray, m: np.ndarray, e: np.ndarray) -> Moments:
    """:func:`cloud_moments` by numpy's sums (the fallback without numba)."""
    w = np.asarray(w, dtype=np.float64)
    m0, e0 = float(m[0]), float(e[0])
    dm = np.asarray(m, dtype=np.float64) - m0
    de = np.asarray(e, dtype=np.float64) - e0
    s = np.array([w.sum(), w @ w, w @ dm, w @ (dm * dm), w @ de, w @ (de * de)])
    return _shifted(_finish(s), m0, e0)


def _chunk_sums(w: Any, m: Any, e: Any, m0: Any, e0: Any, lo: Any, hi: Any, out: Any) -> None:
    s0 = s1 = s2 = s3 = s4 = s5 = 0.0
    for i in range(lo, hi):
        wi = w[i]
        dm = np.float64(m[i]) - m0
        de = np.float64(e[i]) - e0
        s0 += wi
        s1 += wi * wi
        s2 += wi * dm
        s3 += wi * dm * dm
        s4 += wi * de
        s5 += wi * de * de
    out[0], out[1], out[2], out[3], out[4], out[5] = s0, s1, s2, s3, s4, s5


def _exp_chunk(lw: Any, m: Any, lo: Any, hi: Any, w: Any) -> Any:
    """w[i] = exp32(lw[i] − m) in float64 for i in lo … hi−1, ``SUB`` at a time; returns the
    float64 sum in particle order."""
    scaled = np.empty(SUB, np.float32)
    bits = np.empty(SUB, np.uint32)
    two_k = bits.view(np.float32)
    total = 0.0
    for sub in range(lo, hi, SUB):
        mm = min(SUB, hi - sub)
        x_, w_ = lw[sub:sub + mm], w[sub:sub + mm]  # views from 0: the loops vectorise
        for j in range(mm):
            x = x_[j] - m
            low = x < EXP_MIN
            p, b = exp_reduced_scalar(np.float32(0.0) if low else x)
            scaled[j] = np.float32(0.0) if low else p
            bits[j] = b
        for j in range(mm):
            w_[j] = np.float64(scaled[j] * two_k[j])
        for j in range(mm):
            total += w_[j]
    return total


if numba is not None:
    from core.mass.exp32 import exp_reduced_scalar

    _exp = numba.njit(cache=True, nogil=True, error_model="numpy")(_exp_chunk)

    @numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
    def _exp_all(lw, m, w, partial):  # type: ignore[no-untyped-def]
        n = lw.size
        for c in numba.prange(partial.size):
            partial[c] = _exp(lw, m, c * CHUNK, min((c + 1) * CHUNK, n), w)

    @numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
    def _divide(w, s):  # type: ignore[no-untyped-def]
        for i in numba.prange(w.size):
            w[i] /= s

    _sums = numba.njit(cache=True, nogil=True, error_model="numpy")(_chunk_sums)

    @numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
    def _all_chunks(w, m, e, m0, e0, partial):  # type: ignore[no-untyped-def]
        n = w.size
        for c in numba.prange(partial.shape[0]):
            _sums(w, m, e, m0, e0, c * CHUNK, min((c + 1) * CHUNK, n), partial[c])


def normalise(logw: np.ndarray) -> tuple[np.ndarray, float]:
    """(w float64, log Σ_j exp(logw_j)) from float32 log-weights (module docstring); ``-inf``
    entries get weight 0; NaN, ``+inf`` or all ``-inf`` raise."""
    lw = np.asarray(logw)
    if numba is None or lw.dtype != np.float32 or lw.ndim != 1 or lw.size == 0:
        return normalise_log_weights(lw)
    m = float(lw.max())
    if not np.isfinite(m):
        raise ValueError(f"log-weights need a finite maximum, got {m}")
    lw = np.ascontiguousarray(lw)
    w = np.empty(lw.size)
    partial = np.zeros(-(-lw.size // CHUNK))
    if partial.size == 1:
        partial[0] = _exp(lw, np.float32(m), 0, lw.size, w)
        w /= partial[0]
        return w, m + float(np.log(partial[0]))
    with PARALLEL_LOCK:
        _exp_all(lw, np.float32(m), w, partial)
        s = 0.0
        for v in partial:  # in chunk order
            s += float(v)
        _divide(w, s)
    return w, m + float(np.log(s))


def cloud_moments(w: np.ndarray, m: np.ndarray, e: np.ndarray) -> Moments:
    """(ESS = (Σw)²/Σw², weighted mean and σ of ``m``, of ``e``) for the weights ``w``."""
    if numba is None:
        return numpy_moments(w, m, e)
    w = np.ascontiguousarray(w, dtype=np.float64)
    m = np.ascontiguousarray(m, dtype=np.float32)
    e = np.ascontiguousarray(e, dtype=np.float32)
    m0, e0 = float(m[0]), float(e[0])
    partial = np.zeros((-(-w.size // CHUNK), _SUMS))
    if partial.shape[0] == 1:
        _sums(w, m, e, m0, e0, 0, w.size, partial[0])
    else:
        with PARALLEL_LOCK:
            _all_chunks(w, m, e, m0, e0, partial)
    total = partial[0].copy()
    for row in partial[1:]:  # in chunk order
        total += row
    return _shifted(_finish(total), m0, e0)
