"""Residual resampling and the gather of the resampled particles, compiled (numba).

The same ancestors as ``core.resampling.residual`` from the same random numbers (R + 1 standard
exponentials, none when R = 0), so a seeded run is the same on the compiled and the numpy path
(``tests/core/mass/test_fused.py``). What differs is how they are found:

- the R residual draws are counted per particle in one forward walk over the residuals' and
  the sorted uniforms' cumulative sums (the numpy path: chunked ``searchsorted``, then
  ``bincount``), with a sentinel instead of a bounds test;
- the sorted ancestor of slot k is #{i : C_i ≤ k} (C the cumulative copy counts), found as a
  running maximum of the last particle at each C_i, without a branch per copy (a loop over
  each particle's copies mispredicts about once a particle: 3× slower here);
- the ten resampled states are gathered in one walk over the ancestors, on numba's threads
  from ``PARALLEL_MIN`` particles.

:func:`residual` gives the ancestors and :func:`take` the gathered states (for every scheme:
the others draw their ancestors in numpy).
"""

from __future__ import annotations

import numpy as np

from core.mass.dynamics import STATE_FIELDS, PointMassState
from core.mass.fused import PARALLEL_LOCK
from core.mass.normals import CHUNK

try:  # optional, as in core.mass.fused
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None  # type: ignore[assignment]

AVAILABLE = numba is not None
F32 = np.float32
_EPS = float(np.finfo(np.float64).eps)
PARALLEL_MIN = CHUNK  # particles from which the gather runs on numba's threads


def _residual_split(w, scale, tol, copies, resid):  # type: ignore[no-untyped-def]
    """⌊N w_i / Σw + tol⌋ copies and the residuals, as ``resampling._residual_split``: R,
    or −1 when a weight is negative."""
    n = w.size
    total = 0
    negative = False
    for i in range(n):
        wi = w[i]
        negative |= wi < 0.0
        c = int(wi * scale + tol)
        copies[i] = c
        total += c
    if negative:
        return -1
    if total > n:  # the guard overshot: plain floor (resampling module docstring)
        total = 0
        for i in range(n):
            copies[i] = int(w[i] * scale)
            total += copies[i]
    for i in range(n):
        resid[i] = max(w[i] * scale - copies[i], 0.0)
    return n - total


def _count_residual_draws(resid, expo, copies):  # type: ignore[no-untyped-def]
    """Add to ``copies`` the R = expo.size − 1 draws from the residuals, by the sorted uniforms
    u_k = S_k / S_R of the exponentials' partial sums S (``resampling._sorted_uniforms``).

    Particle j gets the u in [c_{j−1}, c_j) of the normalised cumulative residuals c (c[-1] = 1
    exactly), the last particle of positive residual also any u rounded up to 1: the draws of
    ``resampling._search_sorted``. Overwrites ``resid`` and ``expo``.
    """
    n, r = resid.size, expo.size - 1
    acc = 0.0
    for i in range(n):
        acc += resid[i]
        resid[i] = acc
    last_c = resid[n - 1]
    for i in range(n):
        resid[i] /= last_c
    last = 0  # first index with c ≥ 1: the last particle of positive residual
    while resid[last] < 1.0:
        last += 1
    acc = 0.0
    for k in range(r + 1):
        acc += expo[k]
        expo[k] = acc
    total = expo[r]
    for k in range(r):
        expo[k] /= total
    expo[r] = 2.0  # sentinel above every c: the walk below needs no bounds test
    k = 0
    for j in range(last):
        c = resid[j]
        k0 = k
        while expo[k] < c:
            k += 1
        copies[j] += k - k0
    copies[last] += r - k


def _ancestors(copies, top, ancestors):  # type: ignore[no-untyped-def]
    """The sorted ancestors from the copy counts: slot k's is #{i : C_i ≤ k} (C the
    cumulative counts) = max{i : C_i ≤ k} + 1, a running maximum of top[C_i] = i (``top``:
    n + 1 entries of −1). Plain stores: a count per slot (``+= 1``) waits on the store before
    it whenever slots repeat, which they do for every particle without copies (3× slower)."""
    slot = 0
    for i in range(copies.size):
        slot += copies[i]
        top[slot] = i
    j = -1
    for k in range(ancestors.size):
        j = max(j, top[k])
        ancestors[k] = j + 1


def _gather(a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, index,  # type: ignore[no-untyped-def]
            o0, o1, o2, o3, o4, o5, o6, o7, o8, o9):
    """The ten states at ``index`` (on numba's threads; arrays one by one, not in tuples,
    and one statement a state, which numba 0.68's parallel loops need)."""
    for k in prange(index.size):
        j = index[k]
        o0[k] = a0[j]
        o1[k] = a1[j]
        o2[k] = a2[j]
        o3[k] = a3[j]
        o4[k] = a4[j]
        o5[k] = a5[j]
        o6[k] = a6[j]
        o7[k] = a7[j]
        o8[k] = a8[j]
        o9[k] = a9[j]


def _gather_serial(a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, index,  # type: ignore[no-untyped-def]
                   o0, o1, o2, o3, o4, o5, o6, o7, o8, o9):
    """:func:`_gather` on the calling thread. A function of its own: numba's disk cache keys
    a function by its name and place, not by ``parallel``, so one function compiled both
    ways can load the parallel code for the serial call (seen: two threads in it abort)."""
    for k in range(index.size):
        j = index[k]
        o0[k], o1[k], o2[k], o3[k], o4[k] = a0[j], a1[j], a2[j], a3[j], a4[j]
        o5[k], o6[k], o7[k], o8[k], o9[k] = a5[j], a6[j], a7[j], a8[j], a9[j]


if AVAILABLE:
    _jit = numba.njit(cache=True, nogil=True, error_model="numpy")
    _split, _count = _jit(_residual_split), _jit(_count_residual_draws)
    _ancestors_only = _jit(_ancestors)
    _take_threads = numba.njit(cache=True, nogil=True, error_model="numpy",
                               parallel=True)(_gather)
    _take = _jit(_gather_serial)
    prange = numba.prange
else:  # pragma: no cover - depends on the installation
    prange = range  # type: ignore[misc]


def _states(p: PointMassState) -> tuple[np.ndarray, ...]:
    return tuple(np.ascontiguousarray(getattr(p, f), dtype=F32) for f in STATE_FIELDS)


def _copies(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The copy counts of residual resampling: ⌊N w_i⌋ and the R multinomial draws."""
    w = np.ascontiguousarray(weights, dtype=np.float64)
    n = w.size
    total = float(np.sum(w, dtype=np.float64))  # numpy's sum, as the numpy path
    if not (np.isfinite(total) and total > 0.0):
        raise ValueError(f"weights must be finite, non-negative, with a positive sum ({total})")
    copies = np.empty(n, dtype=np.int64)
    resid = np.empty(n)
    r = _split(w, n / total, 4.0 * _EPS * n, copies, resid)
    if r < 0:
        raise ValueError(f"weights must be finite, non-negative, with a positive sum ({total})")
    if r > 0:
        _count(resid, rng.standard_exponential(r + 1), copies)
    return copies


def residual(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``core.resampling.residual`` compiled: the same ancestors from the same draws."""
    copies = _copies(weights, rng)
    ancestors = np.empty(copies.size, dtype=np.int64)
    _ancestors_only(copies, np.full(copies.size + 1, -1, dtype=np.int64), ancestors)
    return ancestors


def take(p: PointMassState, index: np.ndarray) -> PointMassState:
    """``p.take(index)`` compiled (the resampled particles)."""
    out = tuple(np.empty(index.size, dtype=F32) for _ in STATE_FIELDS)
    args = (*_states(p), np.ascontiguousarray(index, dtype=np.int64), *out)
    if index.size <= PARALLEL_MIN:  # threads cost more than they give
        _take(*args)
    else:
        with PARALLEL_LOCK:
            _take_threads(*args)
    return PointMassState(*out)
