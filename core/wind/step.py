"""The wind filter one second at a time: pure ``predict`` and ``update`` a notebook can call.

The same filter as :class:`core.wind.kalman.WindFilterRun` (in 't Veld et al. III.A, eq. 8-16),
written as the textbook pair, one second per call and nothing kept between calls::

    state = start_state(bins, params, x0)
    for k in range(n_seconds):
        state = predict(state, params, k)                 # eq. (12): P += (k - k_last) Q
        state, snap = update(state, bins, params, alt_ft, y, d_nm)  # eq. (8)-(16)

Every call returns new arrays; the inputs are not modified. ``snap`` is the
:class:`core.wind.kalman.WindSnapshot` of that second, field for field what the batch run gives
(tested equal). The batch run is the fast one (one pass for both filters, Cholesky form); this
one is for reading and for stepping by hand. :func:`run_by_steps` applies the pair to a whole
series of reports.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.vectors import wrap_deg
from core.wind.bins import AltitudeBins
from core.wind.kalman import WindFilterParams
from core.wind.snapshot import WindSnapshot


@dataclass(frozen=True)
class WindFilterState:
    """x(k|·) and P(k|·) of one filter at second ``k`` (−1: before the first second)."""

    k: int
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    t0: float = 0.0  # unix s of second 0, for the snapshots' times


def _frozen(a: ArrayLike) -> NDArray[np.float64]:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def start_state(bins: AltitudeBins, params: WindFilterParams, x0: ArrayLike,
                  t0: float = 0.0) -> WindFilterState:
    """x0 (eq. 1, e.g. :func:`core.wind.estimate.initial_state`) and P0 = p0·I, before second 0."""
    x = np.asarray(x0, dtype=float)
    if x.shape != (bins.n,):
        raise ValueError(f"x0 has shape {x.shape}, the bins need ({bins.n},)")
    return WindFilterState(-1, _frozen(x), _frozen(np.eye(bins.n) * params.p0), float(t0))


def predict(state: WindFilterState, params: WindFilterParams, k: int) -> WindFilterState:
    """Eq. (2) and (12) up to second ``k``: A = I, so x stays and P grows by (k − k_last)·Q."""
    if k <= state.k:
        raise ValueError(f"predict to second {k} from second {state.k}: time must move on")
    n = len(state.x)
    P = state.P + np.eye(n) * (k - state.k) * params.q
    return WindFilterState(int(k), state.x, _frozen(P), state.t0)


def update(prior: WindFilterState, bins: AltitudeBins, params: WindFilterParams,
           alt_ft: ArrayLike, y: ArrayLike, d_nm: ArrayLike,
           obs: ArrayLike | None = None) -> tuple[WindFilterState, WindSnapshot]:
    """Eq. (5)-(16) with the reports of second ``prior.k``: the posterior and its snapshot.

    ``alt_ft``, ``y`` (the filter's quantity) and ``d_nm`` (eq. 10) of each report; none at
    all leaves the prior as it is. ``obs``: the reports' indices to record in the snapshot.
    """
    h = np.asarray(alt_ft, dtype=float)
    yv = np.asarray(y, dtype=float)
    d = np.asarray(d_nm, dtype=float)
    m, n = len(h), bins.n
    index = np.arange(m) if obs is None else np.asarray(obs, dtype=np.intp)
    x, P = prior.x, prior.P
    if m == 0:
        empty = np.zeros(0)
        snap = WindSnapshot(
            k=prior.k, t=prior.t0 + prior.k, x_prior=x, P_prior=P, x=x, P=P,
            obs=np.zeros(0, dtype=np.intp), alt_ft=empty, y=empty, d_nm=empty,
            C=np.zeros((0, n)), y_hat=empty, e=empty, R=empty, S=np.zeros((0, 0)),
            K=np.zeros((n, 0)))
        return prior, snap
    C = bins.c_matrix(h)  # eq. (6)-(7)
    y_hat = C @ x  # eq. (8)
    e = yv - y_hat  # eq. (9)
    if params.wrap:  # a direction: the innovation to [-180, 180)
        e = wrap_deg(e)
    R = params.r_alt + params.alpha * d  # eq. (10)-(11), diagonal
    S = C @ P @ C.T + np.diag(R)  # eq. (13)
    CP = C @ P
    K = np.linalg.solve(S, CP).T  # eq. (14): P Cᵀ S⁻¹ (S and P symmetric)
    x_post = x + K @ e  # eq. (15)
    P_post = P - K @ CP  # eq. (16): (I − K C) P
    P_post = 0.5 * (P_post + P_post.T)  # the same matrix, kept exactly symmetric
    post = WindFilterState(prior.k, _frozen(x_post), _frozen(P_post), prior.t0)
    snap = WindSnapshot(
        k=prior.k, t=prior.t0 + prior.k, x_prior=x, P_prior=P, x=post.x, P=post.P, obs=index,
        alt_ft=_frozen(h), y=_frozen(yv), d_nm=_frozen(d), C=_frozen(C), y_hat=_frozen(y_hat),
        e=_frozen(e), R=_frozen(R), S=_frozen(S), K=_frozen(K))
    return post, snap


def run_by_steps(bins: AltitudeBins, params: WindFilterParams, t: ArrayLike, alt_ft: ArrayLike,
                 y: ArrayLike, d_nm: ArrayLike, x0: ArrayLike, t0: float | None = None,
                 k_end: int | None = None) -> Iterator[WindSnapshot]:
    """The snapshot of every second 0..k_end (default: the last with a report), by
    :func:`predict` and :func:`update`; second k holds the reports with t0 + k ≤ t < t0 + k + 1."""
    tt = np.asarray(t, dtype=float)
    if tt.size == 0:
        raise ValueError("a wind filter run needs at least one observation")
    if np.any(np.diff(tt) < 0):
        raise ValueError("observations must be in time order")
    h, yv, d = (np.asarray(a, dtype=float) for a in (alt_ft, y, d_nm))
    start = float(np.floor(tt[0])) if t0 is None else float(t0)
    k_obs = np.floor(tt - start).astype(np.int64)
    last = int(k_obs[-1]) if k_end is None else int(k_end)
    bounds = np.searchsorted(k_obs, np.arange(last + 2), side="left")
    state = start_state(bins, params, x0, start)
    for k in range(last + 1):
        state = predict(state, params, k)
        lo, hi = int(bounds[k]), int(bounds[k + 1])
        state, snap = update(state, bins, params, h[lo:hi], yv[lo:hi], d[lo:hi],
                             obs=np.arange(lo, hi))
        yield snap
