"""The wind filter's pass compiled (numba): eq. (8)-(16) of every second with data in one loop.

:class:`core.wind.kalman.JointRun` without per-aircraft bias slots runs here. Each step does
what its numpy step does, written out for C's two weights per row (eq. 6-7): T = C M is two
rows of M mixed, S = T Cᵀ + R (eq. 13) two columns of T mixed, S = L Lᵀ by Cholesky,
[W | z] = L⁻¹ [C P | e] by forward substitution, then P − WᵀW and X + Wᵀz (eq. 14-16). The
state has 20-40 bins and a second has a few reports, so this is a few thousand multiplications
a second; numpy and LAPACK spent most of their time in the calls around them.

:func:`advance` is one step; :func:`run` loops it over the seconds and keeps what a run keeps.
A replay calls the same :func:`advance` on the same numbers, so a replayed step is the stored
one to the last bit. Compiled on first use (``cache=True``: once per machine).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray


def _advance(M: Any, q_gap: float, n: int, lo: int, hi: int, ci: Any, cw: Any, r: Any,
             Y: Any, wrapped: Any, z_out: Any, diag_l_out: Any) -> tuple[Any, Any]:
    """One step on ``M = [P | -X]`` in place: eq. (12) with ``q_gap``, then (8)-(16). Writes
    z and diag L of its reports; returns [C P | e] (m × (n + F)) and S (eq. 13)."""
    F = M.shape[1] - n
    width = n + F
    for i in range(n):
        M[i, i] += q_gap  # eq. (12)
    m = hi - lo
    T = np.empty((m, width))
    for a in range(m):
        i, w = ci[lo + a], cw[lo + a]
        for j in range(width):  # eq. (8): C P and -C x, two rows of M mixed
            T[a, j] = (1.0 - w) * M[i, j] + w * M[i + 1, j]
        for f in range(F):
            e = T[a, n + f] + Y[lo + a, f]  # eq. (9): e = y - C x
            if wrapped[f]:
                e = (e + 180.0) % 360.0 - 180.0
            T[a, n + f] = e
    S = np.empty((m, m))
    for a in range(m):
        for b in range(m):  # eq. (13): C P Cᵀ ...
            i, w = ci[lo + b], cw[lo + b]
            S[a, b] = (1.0 - w) * T[a, i] + w * T[a, i + 1]
        S[a, a] += r[lo + a]  # ... + R, eq. (10)-(11)
    L = np.zeros((m, m))
    for a in range(m):  # S = L Lᵀ (lower triangle of S)
        for b in range(a + 1):
            acc = S[a, b]
            for c in range(b):
                acc -= L[a, c] * L[b, c]
            if a == b:
                if not acc > 0.0:
                    raise ValueError("S is not positive definite")
                L[a, a] = np.sqrt(acc)
            else:
                L[a, b] = acc / L[b, b]
    WZ = np.empty((m, width))
    for a in range(m):  # [W | z] = L⁻¹ [C P | e]
        d = L[a, a]
        for j in range(width):
            acc = T[a, j]
            for c in range(a):
                acc -= L[a, c] * WZ[c, j]
            WZ[a, j] = acc / d
        diag_l_out[lo + a] = d
        for f in range(F):
            z_out[lo + a, f] = WZ[a, n + f]
    for i in range(n):  # eq. (14)-(16): P - Wᵀ W, X + Wᵀ z (M holds -X)
        for j in range(width):
            acc = 0.0
            for a in range(m):
                acc += WZ[a, i] * WZ[a, j]
            M[i, j] -= acc
    return T, S


_ADVANCE: Any = None  # the compiled _advance, which the compiled _run calls


def _run(M: Any, n: int, q: float, k_steps: Any, bounds: Any, ci: Any, cw: Any, r: Any, Y: Any,
         wrapped: Any, keep: bool, every: int, x_steps: Any, var_steps: Any, checkpoints: Any,
         z_out: Any, diag_l_out: Any) -> None:
    k_prev = -1
    for s in range(len(k_steps)):
        k = k_steps[s]
        if keep and s % every == 0:
            checkpoints[s // every] = M
        _ADVANCE(M, (k - k_prev) * q, n, bounds[s], bounds[s + 1], ci, cw, r, Y, wrapped,
                 z_out, diag_l_out)
        if keep:
            for i in range(n):
                for f in range(M.shape[1] - n):
                    x_steps[s, i, f] = -M[i, n + f]
                var_steps[s, i] = M[i, i]
        k_prev = k


@functools.cache
def compiled() -> tuple[Callable[..., tuple[NDArray[np.float64], NDArray[np.float64]]],
                        Callable[..., None]]:
    """(advance, run), compiled."""
    import numba

    global _ADVANCE
    jit = numba.njit(cache=True, nogil=True, error_model="numpy")
    _ADVANCE = jit(_advance)
    return _ADVANCE, jit(_run)


def inputs(ci: Any, cw: Any, r: Any, Y: Any, wraps: list[bool]) -> tuple[Any, ...]:
    """What the compiled step reads of a run: C's rows (``ci``, ``cw``), R, the reports and
    which channels wrap, as contiguous arrays of its types."""
    return (np.ascontiguousarray(ci, dtype=np.int64), np.ascontiguousarray(cw, dtype=np.float64),
            np.ascontiguousarray(r, dtype=np.float64), np.ascontiguousarray(Y, dtype=np.float64),
            np.array(wraps, dtype=np.bool_))


def advance_step(M: NDArray[np.float64], q_gap: float, n: int, lo: int, hi: int,
                 data: tuple[Any, ...], z: NDArray[np.float64], diag_l: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One step (:func:`_advance`) of a run whose :func:`inputs` are ``data``."""
    advance, _ = compiled()
    return advance(M, q_gap, n, lo, hi, *data, z, diag_l)


def run_pass(M: NDArray[np.float64], n: int, q: float, k_steps: NDArray[np.int64],
             bounds: NDArray[np.int64], data: tuple[Any, ...], keep: bool, every: int,
             x_steps: NDArray[np.float64], var_steps: NDArray[np.float64],
             z: NDArray[np.float64], diag_l: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Every step on ``M`` in place; fills ``x_steps``, ``var_steps`` (``keep``), ``z`` and
    ``diag_l``; returns M before every ``every``-th step (``keep``; else none)."""
    _, run = compiled()
    checkpoints = np.empty(((len(k_steps) + every - 1) // every if keep else 0, *M.shape))
    run(M, n, q, np.asarray(k_steps, dtype=np.int64), np.asarray(bounds, dtype=np.int64),
        *data, keep, every, x_steps, var_steps, checkpoints, z, diag_l)
    return list(checkpoints)
