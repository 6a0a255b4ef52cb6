"""Particle-filter resampling schemes, log-domain weight normalisation and effective sample size.

Every scheme is a plain function ``ancestors = scheme(weights, rng)``:

- ``weights``: shape (N,), float64 or float32, non-negative. They should sum to one; round-off is
  tolerated because they are renormalised through their (float64) cumulative sum.
- ``rng``: a ``numpy.random.Generator``; the scheme's only source of randomness.
- returns int64 ancestor indices, shape (N,), in [0, N), **sorted ascending** (so the caller's
  ``particles[ancestors]`` gather walks memory forwards). A particle of weight zero never appears.

Schemes (registered by name in ``RESAMPLERS``; ``resample(name, weights, rng)`` picks one):

``residual`` (the paper's, Sun et al. §III, after Liu & Chen 1998)
    Particle i gets ⌊N·w_i⌋ copies; the R = N − Σ⌊N·w_i⌋ remaining ancestors are drawn
    *multinomially* from the residual weights (N·w_i − ⌊N·w_i⌋)/R, as in Liu & Chen. Counts lie in
    ⌊N·w_i⌋ .. ⌊N·w_i⌋ + R. (filterpy's ``residual_resample`` uses w_i − ⌊N·w_i⌋ for the
    residual, filterpy issue #290, which biases it; this one does not.)
``residual-systematic``
    The same deterministic part, with the R remaining ancestors drawn *systematically* from the
    residual weights: counts lie in ⌊N·w_i⌋ .. ⌊N·w_i⌋ + 1. Not the paper's; offered because it is
    the common low-variance variant.
``systematic`` (Douc & Cappé 2005)
    One uniform U; u_k = (k + U)/N. Counts lie in ⌊N·w_i⌋ .. ⌈N·w_i⌉.
``stratified`` (Douc & Cappé 2005)
    One uniform per stratum; u_k = (k + U_k)/N. Counts lie in ⌊N·w_i⌋ − 1 .. ⌈N·w_i⌉ + 1.
``multinomial`` (Douc & Cappé 2005)
    N i.i.d. draws from w (the reference scheme, highest variance).

How it is made fast (no Python loop over particles):

- Systematic and stratified never search: with c_i = Σ_{j≤i} w_j, the number of points u_k below
  c_i is ⌈N·c_i − U⌉ (systematic) or ⌊N·c_i⌋ + [U_⌊N·c_i⌋ < frac(N·c_i)] (stratified), both
  O(N) element-wise. The same inverse-CDF as ``searchsorted(c, u, side="right")``.
- Multinomial uses sorted uniforms from normalised cumulative exponential spacings (O(N), no sort),
  then a chunked ``searchsorted`` whose sub-arrays stay in cache.
- From cumulative counts C_i the sorted ancestor vector is ``cumsum(bincount(C))[:N]``
  (faster than ``np.repeat`` here).

Round-off guards (documented choices):

- The cumulative sum is taken in float64 and divided by its last value, so c_{N−1} is exactly 1
  (x/x = 1 in IEEE arithmetic) and trailing zero weights also sit at exactly 1: no index N, and no
  zero-weight particle, can be drawn.
- Residual: ⌊N·w_i⌋ is taken as ⌊N·w_i + 4·ε·N⌋ (ε the float64 machine epsilon), so weights that
  are integers of 1/N up to round-off (e.g. uniform 1/49, where 49·(1/49) = 0.99999...) get their
  copies deterministically. The bias this could add is below 4·ε·N per particle; if it would make
  R negative, the plain floor is used.

Random numbers consumed (so a seeded run is reproducible): systematic 1 uniform; stratified N + 1
uniforms; multinomial N + 1 standard exponentials; residual R + 1 standard exponentials (none when
R = 0); residual-systematic 1 uniform (none when R = 0).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.errors import ParameterError

Resampler = Callable[[ArrayLike, np.random.Generator], NDArray[np.int64]]

_EPS = float(np.finfo(np.float64).eps)
_CHUNK = 4096  # keys per searchsorted call in _search_sorted: keeps each sub-array in cache


def _cumulative(weights: ArrayLike) -> NDArray[np.float64]:
    """Normalised float64 cumulative weights c, with c[-1] == 1 exactly."""
    w = np.asarray(weights)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"weights must be a non-empty 1-D array, got shape {w.shape}")
    c = np.cumsum(w, dtype=np.float64)
    total = c[-1]
    if not (np.isfinite(total) and total > 0.0) or float(w.min()) < 0.0:
        raise ValueError(f"weights must be finite, non-negative, with a positive sum ({total})")
    c /= total
    return c


def _ancestors_from_cumulative_counts(C: NDArray[np.int64], N: int) -> NDArray[np.int64]:
    """Sorted ancestors from cumulative copy counts C (non-decreasing, C[-1] == N).

    Ancestor of slot j is #{i : C_i ≤ j}, the particle whose count range [C_{i-1}, C_i) holds j.
    """
    a = np.bincount(C, minlength=N + 1)[:N]
    return np.cumsum(a, out=a)


def _search_sorted(c: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.int64]:
    """``searchsorted(c, u, side="right")`` for sorted u, clipped to the last positive weight.

    In chunks of sorted keys: each chunk only searches the slice of c between its first and last
    key, which stays in cache (measured 1.4x faster than one call at 10^6 particles for spread
    weights, 4x for concentrated ones).
    """
    N = c.size
    out = np.empty(u.size, dtype=np.int64)
    for s in range(0, u.size, _CHUNK):  # loop over ~N/4096 chunks, not particles
        keys = u[s:s + _CHUNK]
        lo = int(np.searchsorted(c, keys[0], side="right"))
        hi = min(int(np.searchsorted(c, keys[-1], side="right")) + 1, N)
        part = out[s:s + _CHUNK]
        part[:] = np.searchsorted(c[lo:hi], keys, side="right")
        part += lo
    # u < 1 = c[-1] always lands below N; a u rounded up to 1.0 would give N: take the last
    # particle with positive weight instead (c is 1 from it onwards).
    last = int(np.searchsorted(c, 1.0, side="left"))
    np.minimum(out, last, out=out)
    return out


def _sorted_uniforms(M: int, rng: np.random.Generator) -> NDArray[np.float64]:
    """M sorted i.i.d. U(0,1) draws in O(M): normalised partial sums of M + 1 exponentials."""
    S = rng.standard_exponential(M + 1)
    np.cumsum(S, out=S)
    u = S[:M]
    u /= S[M]
    return u


def multinomial(weights: ArrayLike, rng: np.random.Generator) -> NDArray[np.int64]:
    """Multinomial resampling: N i.i.d. ancestors drawn from ``weights`` (sorted output)."""
    c = _cumulative(weights)
    return _search_sorted(c, _sorted_uniforms(c.size, rng))


def _systematic_cumulative_counts(c: NDArray[np.float64], M: int,
                                  rng: np.random.Generator) -> NDArray[np.int64]:
    """C_i = #{k < M : (k + U)/M < c_i} = ⌈M·c_i − U⌉ for one U ~ U(0,1). Overwrites c.

    In 0..M since 0 ≤ c_i ≤ 1 and 0 ≤ U < 1; c_i = 1 gives exactly M.
    """
    U = rng.random()
    np.multiply(c, M, out=c)
    c -= U
    np.ceil(c, out=c)
    return c.astype(np.int64)


def systematic(weights: ArrayLike, rng: np.random.Generator) -> NDArray[np.int64]:
    """Systematic resampling: u_k = (k + U)/N with one U ~ U(0,1) (sorted output)."""
    c = _cumulative(weights)
    N = c.size
    return _ancestors_from_cumulative_counts(_systematic_cumulative_counts(c, N, rng), N)


def stratified(weights: ArrayLike, rng: np.random.Generator) -> NDArray[np.int64]:
    """Stratified resampling: u_k = (k + U_k)/N, one U_k ~ U(0,1) per stratum (sorted output)."""
    c = _cumulative(weights)
    N = c.size
    U = rng.random(N + 1)  # U[N] is only compared with frac = 0 (where c_i = 1): never counts
    np.multiply(c, N, out=c)  # N·c_i
    k = np.floor(c)
    c -= k  # frac(N·c_i)
    k_int = k.astype(np.int64)
    np.take(U, k_int, out=k)  # the point of stratum ⌊N c_i⌋
    # C_i = #{k : u_k < c_i}: the ⌊N c_i⌋ strata wholly below c_i, plus stratum ⌊N c_i⌋ if its
    # point falls below c_i
    k_int += k < c
    return _ancestors_from_cumulative_counts(k_int, N)


def _residual_split(weights: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.float64], int]:
    """Deterministic copies ⌊N·w_i⌋, residuals N·w_i − ⌊N·w_i⌋ and R = N − Σ⌊N·w_i⌋."""
    w = np.asarray(weights)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"weights must be a non-empty 1-D array, got shape {w.shape}")
    total = float(np.sum(w, dtype=np.float64))
    if not (np.isfinite(total) and total > 0.0) or float(w.min()) < 0.0:
        raise ValueError(f"weights must be finite, non-negative, with a positive sum ({total})")
    N = w.size
    tol = 4.0 * _EPS * N  # round-off guard, see module docstring
    Nw = np.multiply(w, N / total, dtype=np.float64)  # N·w_i (Liu & Chen; not w_i: filterpy #290)
    copies = np.empty(N, dtype=np.int64)
    # ⌊N·w_i + tol⌋ written straight to int64 (truncation is floor for values ≥ 0)
    np.add(Nw, tol, out=copies, casting="unsafe")
    R = N - int(copies.sum())
    if R < 0:  # the guard overshot (only near N ~ 1e8): plain floor
        copies[:] = Nw
        R = N - int(copies.sum())
    Nw -= copies  # residual N·w_i − ⌊N·w_i⌋
    np.maximum(Nw, 0.0, out=Nw)
    return copies, Nw, R


def _residual(weights: ArrayLike, rng: np.random.Generator, remainder: str) -> NDArray[np.int64]:
    copies, resid, R = _residual_split(weights)
    N = copies.size
    if R > 0:
        c_resid = np.cumsum(resid, out=resid)
        c_resid /= c_resid[-1]
        if remainder == "multinomial":  # R i.i.d. draws from the residual weights
            copies += np.bincount(_search_sorted(c_resid, _sorted_uniforms(R, rng)),
                                  minlength=N)
        else:  # systematic over R points: each particle gets 0 or 1 extra copy
            C_extra = _systematic_cumulative_counts(c_resid, R, rng)
            copies[0] += C_extra[0]
            copies[1:] += np.diff(C_extra)
    return _ancestors_from_cumulative_counts(np.cumsum(copies, out=copies), N)


def residual(weights: ArrayLike, rng: np.random.Generator) -> NDArray[np.int64]:
    """Residual resampling (Liu & Chen 1998, the paper's): ⌊N·w_i⌋ copies, the rest multinomial."""
    return _residual(weights, rng, "multinomial")


def residual_systematic(weights: ArrayLike, rng: np.random.Generator) -> NDArray[np.int64]:
    """Residual resampling with the R remaining ancestors drawn systematically."""
    return _residual(weights, rng, "systematic")


RESAMPLERS: dict[str, Resampler] = {
    "residual": residual,
    "systematic": systematic,
    "stratified": stratified,
    "multinomial": multinomial,
    "residual-systematic": residual_systematic,
}


def resample(name: str, weights: ArrayLike, rng: np.random.Generator) -> NDArray[np.int64]:
    """Sorted int64 ancestor indices from the scheme registered as ``name``."""
    try:
        scheme = RESAMPLERS[name]
    except KeyError:
        known = ", ".join(RESAMPLERS)
        raise ParameterError(f"unknown resampling scheme {name!r}; known: {known}") from None
    return scheme(weights, rng)


def effective_sample_size(weights: ArrayLike) -> float:
    """ESS = (Σ w)² / Σ w² (= 1/Σ w² for normalised weights): N for uniform, 1 for one-hot."""
    w = np.asarray(weights, dtype=np.float64)
    s = float(w.sum())
    return s * s / float(np.dot(w, w))


def normalise_log_weights(logw: ArrayLike) -> tuple[NDArray[np.float64], float]:
    """Weights w_i = exp(logw_i) / Σ_j exp(logw_j) in float64, and log Σ_j exp(logw_j).

    Log-sum-exp around the maximum, so log-weights like −1e5 (exp underflows to 0) still give
    weights that sum to one. ``-inf`` entries get weight 0; NaN, ``+inf`` or all ``-inf`` raise.
    float32 log-weights (the particle filter's) take their exp in float32, as precise as they
    are themselves, and 3× faster; the sum and the division are float64.
    """
    lw = np.asarray(logw)
    if lw.ndim != 1 or lw.size == 0:
        raise ValueError(f"log-weights must be a non-empty 1-D array, got shape {lw.shape}")
    m = float(lw.max())  # float32 log-weights: the same maximum as of their float64 values
    if not np.isfinite(m):
        raise ValueError(f"log-weights need a finite maximum, got {m}")
    if lw.dtype == np.float32:  # exp in float32 (SIMD), no less precise than the inputs:
        e = np.subtract(lw, np.float32(m))  # exp(lw ± |lw| ε₃₂); below e⁻¹⁰³ of the maximum
        np.exp(e, out=e)  # a weight underflows to 0 (in float64: e⁻⁷⁴⁵)
        w = e.astype(np.float64)
    else:
        w = np.subtract(lw, m, dtype=np.float64)  # in float64, into one new array
        np.exp(w, out=w)
    s = float(w.sum())  # ≥ 1: the maximum contributes exp(0)
    w /= s
    return w, m + float(np.log(s))
