"""The segment posterior's EKF arithmetic compiled (numba): the covariance's time update and
the measurement update of every (m, η) node.

numpy's batched (G, 8, 8) products walk G small matrices and allocate their intermediates.
Here the covariances are held node-last, P[i, k, g], so each loop runs over the nodes on SIMD
lanes. The same equations
as ``segment_posterior.update`` and its ``J @ P @ Jᵀ + Q``, summed in another order (equal to
float64 rounding, tested against them). numba is optional: :data:`AVAILABLE` is False without
it and the numpy functions run.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from core.mass.fused import PARALLEL_LOCK

try:  # optional, as in core.mass.fused
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None  # type: ignore[assignment]

AVAILABLE = numba is not None
LOG_2PI = math.log(2.0 * math.pi)


def _predict(p: Any, jac: Any, nonzero: Any, q_diag: Any, g: Any, q_psi: Any) -> None:
    """P ← J P Jᵀ + Q in place (p, jac: (8, 8, G) C-contiguous), over J's nonzero entries
    (``nonzero`` (8, 8) bool, the same at every node) and P's upper triangle, mirrored;
    Q = diag(q_diag) + q_psi g gᵀ on the airspeed (states 3, 4; g: (2, G))."""
    nodes = p.shape[2]
    jp = np.zeros((8, 8, nodes))
    for i in range(8):
        for m in range(8):
            if nonzero[i, m]:
                left = jac[i, m]
                for k in range(8):
                    row, right = jp[i, k], p[m, k]
                    for n in range(nodes):
                        row[n] += left[n] * right[n]
    for i in range(8):
        for k in range(i, 8):
            out = p[i, k]
            for n in range(nodes):
                out[n] = q_diag[i] if i == k else 0.0
            for m in range(8):
                if nonzero[k, m]:
                    left, right = jp[i, m], jac[k, m]
                    for n in range(nodes):
                        out[n] += left[n] * right[n]
    for a in range(2):
        for b in range(a, 2):
            out, ga, gb = p[3 + a, 3 + b], g[a], g[b]
            for n in range(nodes):
                out[n] += q_psi * ga[n] * gb[n]
    for i in range(8):
        for k in range(i + 1, 8):
            p[k, i, :] = p[i, k, :]


def _update(x: Any, p: Any, y: Any, r: Any, first: Any, second: Any, ll: Any) -> None:
    """``segment_posterior.update`` in place, node-last (x: (8, G), p: (8, 8, G)): components
    j with states first[j] (+ second[j] ≥ 0), observed y[j], variance r[j]; ll (G,)."""
    nodes = x.shape[1]
    hp = np.empty((8, nodes))
    gain = np.empty((8, nodes))
    s_var = np.empty(nodes)
    innovation = np.empty(nodes)
    ll[:] = 0.0
    for j in range(y.size):
        a, b = first[j], second[j]
        for k in range(8):
            out, pa, pb = hp[k], p[a, k], p[b if b >= 0 else a, k]
            if b >= 0:
                for n in range(nodes):
                    out[n] = pa[n] + pb[n]
            else:
                out[:] = pa
        xa, xb = x[a], x[b if b >= 0 else a]
        ha, hb = hp[a], hp[b if b >= 0 else a]
        for n in range(nodes):
            s = (ha[n] + hb[n] if b >= 0 else ha[n]) + r[j]
            v = y[j] - (xa[n] + xb[n] if b >= 0 else xa[n])
            s_var[n] = s
            innovation[n] = v
            ll[n] -= 0.5 * (v * v / s + math.log(s) + LOG_2PI)
        for k in range(8):
            gk, hk, xk = gain[k], hp[k], x[k]
            for n in range(nodes):
                gk[n] = hk[n] / s_var[n]
                xk[n] += gk[n] * innovation[n]
        for k in range(8):
            gk = gain[k]
            for m in range(8):
                out, hm = p[k, m], hp[m]
                for n in range(nodes):
                    out[n] -= gk[n] * hm[n]
    for k in range(8):
        for m in range(k + 1, 8):
            upper, lower = p[k, m], p[m, k]
            for n in range(nodes):
                sym = 0.5 * (upper[n] + lower[n])
                upper[n] = sym
                lower[n] = sym


if AVAILABLE:
    _predict_jit = numba.njit(cache=True, nogil=True, error_model="numpy")(_predict)
    _update_jit = numba.njit(cache=True, nogil=True, error_model="numpy")(_update)


def predict(p: np.ndarray, jac: np.ndarray, q_diag: np.ndarray, g: np.ndarray,
            q_psi: float) -> np.ndarray:
    """J P Jᵀ + Q of every node, node-last (8, 8, G), into ``p`` (see :func:`_predict`)."""
    jac = np.ascontiguousarray(jac)
    nonzero = np.any(jac != 0.0, axis=2)
    with PARALLEL_LOCK:
        _predict_jit(p, jac, nonzero, np.asarray(q_diag, dtype=np.float64),
                     np.ascontiguousarray(g), float(q_psi))
    return p


def update(x: np.ndarray, p: np.ndarray, y: np.ndarray, r: np.ndarray,
           observed_states: list[np.ndarray]) -> np.ndarray:
    """``segment_posterior.update`` node-last, ``x`` (8, G) and ``p`` (8, 8, G) in place:
    log N(y; h(x), S) of each node (G,)."""
    used = np.flatnonzero(np.isfinite(y))
    first = np.array([observed_states[j][0] for j in used], dtype=np.int64)
    second = np.array([observed_states[j][1] if len(observed_states[j]) > 1 else -1
                       for j in used], dtype=np.int64)
    ll = np.empty(x.shape[1])
    with PARALLEL_LOCK:
        _update_jit(x, p, np.ascontiguousarray(y[used], dtype=np.float64),
                    np.ascontiguousarray(np.asarray(r, dtype=np.float64)[used]), first, second,
                    ll)
    return ll
