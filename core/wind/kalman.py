"""The wind-profile Kalman filter of in 't Veld et al., section III.A, steps 1-6.

Symbols (paper's notation):

====== ================================================================= ===========
symbol meaning                                                           shape
====== ================================================================= ===========
x      wind state, one value per altitude bin (speed, direction or a      (n,)
       wind component), eq. (4)
P      prediction error covariance                                       (n, n)
A      transition matrix, the identity (no system dynamics), eq. (2)
Q      process noise covariance, ``q·I``, added every second, eq. (12)   (n, n)
y      observations of one second, eq. (5)                               (m,)
C      two interpolation weights per row, eq. (6)-(7)                    (m, n)
ŷ, e   predicted observation and innovation, eq. (8)-(9)                 (m,)
R      ``R_alt + α·d`` on the diagonal, d in NM from the own track,      (m, m)
       eq. (10)-(11)
S      innovation covariance, eq. (13)                                   (m, m)
K      Kalman gain, eq. (14)                                             (n, m)
====== ================================================================= ===========

The filter runs at 1 Hz from the second of the first observation. Second k holds the
observations with ``t0 + k <= t < t0 + k + 1``. A second without observations only adds Q to P
(eq. 12); since A = I that needs no matrix work: the run keeps the last posterior and adds
``gap·Q`` when the next observation arrives, which is the same P.

For a direction filter (``wrap=True``) the state is kept as a continuous angle (not reduced to
[0, 360)), so that interpolating two neighbouring bins never averages 350° and 10° to 180°; the
innovation e is wrapped to [-180, 180) (eq. 9). Reported directions are reduced to [0, 360).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dpotrf, dtrtrs

from core.wind.aircraft_bias import BiasSlots
from core.wind.bins import AltitudeBins
from core.wind.compiled_pass import advance_step, inputs, run_pass
from core.wind.consistency import Consistency, Innovations, chi2_bounds
from core.wind.params import MIN_REFERENCE_FT as MIN_REFERENCE_FT
from core.wind.params import POWER_LAW_P as POWER_LAW_P
from core.wind.params import WindFilterParams as WindFilterParams
from core.wind.params import power_law as power_law
from core.wind.snapshot import WindSnapshot, frozen

LOG_2PI = float(np.log(2.0 * np.pi))
CHECKPOINT_STEPS = 32  # steps between the kept copies of M (JointRun.replay)


class JointRun:
    """Filters that share C, R up to a scale, Q up to the same scale, and P0 likewise.

    Such filters have the same gain K and P up to that scale (K = P Cᵀ(C P Cᵀ + R)⁻¹ is unchanged
    when P, R and Q are all multiplied by s), so they are run in one pass: the covariance work
    is done once and each filter only adds its own ``x + K e``. The speed and direction filters
    are such a pair (``core.wind.estimate.DIRECTION_SCALE``), and so are the two components.

    The pass keeps ``M = [P | -X]`` (N × (N + F)) so that one product gives ``[C P | -C X]``.
    With S = L Lᵀ (Cholesky) and ``[W | z] = L⁻¹ [C P | e]``, eq. (15)-(16) are
    ``X ← X + Wᵀ z`` and ``P ← P − Wᵀ W``: (C P)ᵀ S⁻¹ [C P | e] without forming K.
    The same factor gives each second's consistency for free: ``NIS = eᵀ S⁻¹ e = zᵀ z`` and
    ``log det S = 2 Σ log diag L`` (see :mod:`core.wind.consistency`).

    With ``aircraft`` given and ``params.bias_var > 0`` the state gains one bias per aircraft in
    view (:mod:`core.wind.aircraft_bias`, not in the paper): N = n + B, the stored states and
    covariances stay those of the n bins. ``keep=False`` stores no states (a likelihood-only pass
    for tuning). Without bias slots the pass runs compiled (:mod:`core.wind.compiled_pass`);
    ``compiled=False`` runs the numpy and LAPACK steps below instead.
    """

    def __init__(self, bins: AltitudeBins, params: WindFilterParams, t: NDArray[np.float64],
                 alt_ft: NDArray[np.float64], Y: NDArray[np.float64], d_nm: NDArray[np.float64],
                 X0: NDArray[np.float64], t0: float | None = None,
                 channels: tuple[tuple[float, bool], ...] = ((1.0, False),),
                 aircraft: NDArray[np.object_] | None = None, keep: bool = True,
                 compiled: bool = True) -> None:
        if not len(t):
            raise ValueError("a wind filter run needs at least one observation")
        if np.any(np.diff(t) < 0):
            raise ValueError("observations must be in time order")
        self.bins, self.params, self.channels = bins, params, channels
        self.t0 = float(np.floor(t[0])) if t0 is None else float(t0)
        self.t, self.alt_ft, self.d_nm = t, alt_ft, d_nm
        self.Y = np.asarray(Y, dtype=float).reshape(len(t), len(channels))
        self.X0 = np.asarray(X0, dtype=float).reshape(bins.n, len(channels))
        # eq. (6)-(7): C's two weights per observation; its dense rows are made per second
        self._ci, self._cw = bins.weights(alt_ft)
        self._cw_low = 1.0 - self._cw
        self.r = params.r_alt + params.alpha * d_nm  # eq. (10)-(11), in the base unit
        k_obs = np.floor(t - self.t0).astype(np.int64)
        self.k_steps, starts = np.unique(k_obs, return_index=True)
        self.bounds = np.append(starts, len(t))
        self.n_steps = int(self.k_steps[-1]) + 1
        self.m_steps = np.diff(self.bounds)  # reports per second with data
        self.slots: BiasSlots | None = None
        if aircraft is not None and params.bias_var > 0:
            self.slots = BiasSlots.assign(np.asarray(aircraft), t, k_obs, self.k_steps)
        self.keep = keep
        # compiled (core.wind.compiled_pass) unless bias slots widen the state or the caller
        # asks for the numpy and LAPACK pass, the reference the tests compare it with
        self.compiled = compiled and self.slots is None
        F = len(channels)
        steps = len(self.k_steps) if keep else 0
        # Kept per second with data: x and diag P; M = [P | -X] every CHECKPOINT_STEPS steps,
        # from which :meth:`replay` reruns any step to the same bits. 10⁶ seconds with data
        # keep 0.6 GB, not 3.9 GB (21 bins); S and [C P | e] are never kept.
        self.x_steps = np.empty((steps, bins.n, F))  # X(k|k)
        self.var_steps = np.empty((steps, bins.n))  # diag P(k|k)
        self._checkpoints: list[NDArray[np.float64]] = []  # M before step j·CHECKPOINT_STEPS
        # z = L⁻¹ e and diag L of every report (rows of its second), for NIS and log det S
        self._z = np.empty((len(t), F))
        self._diag_l = np.empty(len(t))
        # the prior bias of each report's aircraft (bias slots only; else 0, kept as no rows)
        self.bias_prior = np.zeros((len(t) if self.slots is not None else 0, F))
        self._n, self._N = bins.n, self._width
        self._bounds = self.bounds.tolist()
        self._wrapped = [f for f, (_, wrap) in enumerate(channels) if wrap]
        self._row_start = np.arange(int(self.m_steps.max()))
        if self.compiled:
            self._data = inputs(self._ci, self._cw, self.r, self.Y, [w for _, w in channels])
        self._run()
        scale = np.array([c for c, _ in channels])
        m = self.m_steps.astype(float)
        sq = np.add.reduceat(self._z**2, starts, axis=0)  # zᵀz per second, base unit
        self.nis = sq / scale  # eᵀ (c S)⁻¹ e per channel
        logdet = 2.0 * np.add.reduceat(np.log(self._diag_l), starts)
        self.logdet = logdet[:, None] + m[:, None] * np.log(scale)  # log det (c S)
        self.log_lik = -0.5 * (self.nis + self.logdet + m[:, None] * LOG_2PI)  # log N(e; 0, S)

    @property
    def _width(self) -> int:
        """N: the bins, and the bias slots when there are."""
        return self.bins.n + (0 if self.slots is None else self.slots.n_slots)

    def _initial_m(self) -> NDArray[np.float64]:
        n, N, F, p = self.bins.n, self._width, len(self.channels), self.params
        M = np.zeros((N, N + F))
        M[:n, :n] = np.eye(n) * p.p0
        M[:n, N:] = -self.X0
        if self.slots is not None:
            M[n:N, n:N] = np.eye(N - n) * p.bias_var  # stationary prior of every bias slot
        return M

    def _run(self) -> None:
        if self.compiled:
            self._checkpoints = run_pass(
                self._initial_m(), self._n, float(self.params.q), self.k_steps, self.bounds,
                self._data, self.keep, CHECKPOINT_STEPS, self.x_steps, self.var_steps, self._z,
                self._diag_l)
            return
        n, N = self.bins.n, self._width
        M = self._initial_m()
        keep = self.keep
        x_steps, var_steps = self.x_steps, self.var_steps
        diag = np.arange(n)
        p_diag = self._diagonal_view(M)
        advance = self._advance
        k_prev = -1
        for s, k in enumerate(self.k_steps.tolist()):
            if keep and s % CHECKPOINT_STEPS == 0:
                self._checkpoints.append(M.copy())
            advance(M, p_diag, s, k - k_prev)
            if keep:
                np.negative(M[:n, N:], out=x_steps[s])
                var_steps[s] = M[diag, diag]
            k_prev = k

    def _diagonal_view(self, M: NDArray[np.float64]) -> NDArray[np.float64]:
        """A writable view of P's diagonal inside M, for eq. (12) without fancy indexing."""
        return np.lib.stride_tricks.as_strided(M, shape=(self.bins.n,),
                                               strides=((M.shape[1] + 1) * 8,))

    def _advance(self, M: NDArray[np.float64], p_diag: NDArray[np.float64], s: int, gap: int
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Update step s on ``M = [P | -X]`` in place (``p_diag``: the view of its diagonal),
        ``gap`` seconds after the step before: eq. (12), then (8)-(16). Returns ``[C P | e]``
        and S (eq. 13) of the step."""
        n, q, p = self._n, self.params.q, self.params
        slots = self.slots
        if self.compiled:  # the compiled step, as the compiled pass ran it
            return advance_step(M, gap * q, n, self._bounds[s], self._bounds[s + 1],
                                self._data, self._z, self._diag_l)
        N = self._N
        B = N - n
        p_diag += gap * q  # eq. (12), once per second since the last update
        if slots is not None:
            slots.predict(M, n, gap, s, p.bias_var, p.bias_tau_s)
        lo, hi = self._bounds[s], self._bounds[s + 1]
        Cs = self.c_rows(lo, hi, N)
        T = np.dot(Cs, M)  # [C P | -C x]: eq. (8) with the sign of M
        if B:
            self.bias_prior[lo:hi] = -np.dot(Cs[:, n:], M[n:N, N:])
        T[:, N:] += self.Y[lo:hi]  # e = y - C x, eq. (9)
        for f in self._wrapped:  # direction: e to [-180, 180)
            e = T[:, N + f]
            np.remainder(e + 180.0, 360.0, out=e)
            e -= 180.0
        S = np.dot(T[:, :N], Cs.T)  # eq. (13): C P Cᵀ ...
        r = self.r
        if hi - lo == 1:
            S += r[lo]  # ... + R(k)
            sd = np.sqrt(S[0, 0])
            WZ = T / sd
            self._diag_l[lo] = sd
        else:
            S.flat[:: hi - lo + 1] += r[lo:hi]  # ... + R(k)
            L, info = dpotrf(S, lower=1, clean=0)  # S = L Lᵀ
            if info != 0:
                raise np.linalg.LinAlgError("S is not positive definite")
            WZ, _ = dtrtrs(L, T, lower=1)  # [W | z] = L⁻¹ [C P | e]
            self._diag_l[lo:hi] = L.diagonal()
        W = WZ[:, :N]
        self._z[lo:hi] = WZ[:, N:]
        # eq. (14)-(16) with K = P Cᵀ S⁻¹ = Wᵀ L⁻¹: (I - K C) P = P - Wᵀ W, whose product
        # numpy computes as a symmetric rank-m update (exactly symmetric P), and
        # x + K e = x + Wᵀ z
        M[:, :N] -= W.T @ W
        M[:, N:] -= np.dot(W.T, WZ[:, N:])
        return T, S

    def replay(self, s: int) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                      NDArray[np.float64], NDArray[np.float64]]:
        """Step s again from the checkpoint before it: M before its eq. (12), M after its
        update (bins only: n × (n + F)), and its ``[C P | e]`` (bins' columns) and S."""
        first = s // CHECKPOINT_STEPS * CHECKPOINT_STEPS
        for u, step in enumerate(self._steps_from(first), start=first):
            if u == s:
                return step
        raise IndexError(f"update step {s} of a run of {len(self.k_steps)}")

    def replay_all(self) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64],
                                           NDArray[np.float64], NDArray[np.float64]]]:
        """:meth:`replay` of every step in order, in one pass from the start."""
        return self._steps_from(0)

    def _steps_from(self, first: int) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64],
                                                        NDArray[np.float64], NDArray[np.float64]]]:
        """The steps from ``first`` (a multiple of CHECKPOINT_STEPS) on, rerun from its
        checkpoint: (M before, M after, [C P | e], S) of each, bins only."""
        if not self.keep:
            raise ValueError("a run made with keep=False keeps no states to replay")
        M = self._checkpoints[first // CHECKPOINT_STEPS].copy()
        p_diag = self._diagonal_view(M)
        n, N = self.bins.n, self._width
        cols = np.r_[0:n, N:M.shape[1]]
        ks = self.k_steps.tolist()
        k_prev = ks[first - 1] if first > 0 else -1
        for s in range(first, len(ks)):
            before = M[:n][:, cols]
            T, S = self._advance(M, p_diag, s, ks[s] - k_prev)
            yield before, M[:n][:, cols], T[:, cols], S
            k_prev = ks[s]

    def c_rows(self, lo: int, hi: int, width: int | None = None) -> NDArray[np.float64]:
        """Dense rows lo..hi of C (eq. 6), ``width`` columns: the bins, then (with bias slots)
        a 1 in each report's aircraft slot (y = C x + b_aircraft + v)."""
        n = self._n
        width = n if width is None else width
        c = np.zeros((hi - lo) * width)
        flat = self._row_start[: hi - lo] * width + self._ci[lo:hi]  # (row, i), row-major
        c[flat] = self._cw_low[lo:hi]
        c[flat + 1] = self._cw[lo:hi]
        if self.slots is not None and width > n:
            c[self._row_start[: hi - lo] * width + n + self.slots.slot[lo:hi]] = 1.0
        return c.reshape(hi - lo, width)

class WindFilterRun:
    """A whole run of one filter over time-ordered observations (one channel of a JointRun).

    Holds the posterior of every second that had observations; any second's
    :class:`WindSnapshot` is rebuilt from those on request (a second without data is the previous
    posterior plus ``gap·Q``), so the run costs no work for the empty seconds.
    """

    def __init__(self, bins: AltitudeBins, params: WindFilterParams, t: NDArray[np.float64],
                 alt_ft: NDArray[np.float64], y: NDArray[np.float64], d_nm: NDArray[np.float64],
                 x0: NDArray[np.float64], t0: float | None = None, *,
                 joint: JointRun | None = None, channel: int = 0,
                 aircraft: NDArray[np.object_] | None = None) -> None:
        if joint is None:
            joint = JointRun(bins, params, t, alt_ft, y, d_nm, x0, t0,
                             channels=((1.0, params.wrap),), aircraft=aircraft)
        self.joint, self.channel = joint, channel
        self.scale = joint.channels[channel][0]
        self.bins, self.params = joint.bins, params
        self.t0, self.n_steps, self.k_steps = joint.t0, joint.n_steps, joint.k_steps
        self.t, self.alt_ft, self.d_nm = joint.t, joint.alt_ft, joint.d_nm
        self.y = joint.Y[:, channel]
        self.x0 = joint.X0[:, channel]
        self.r = joint.r * self.scale
        self.xs = joint.x_steps[:, :, channel]  # posterior x of each update step

    @classmethod
    def channels_of(cls, joint: JointRun, params: list[WindFilterParams]) -> list[WindFilterRun]:
        """One run per channel of ``joint``; ``params[f]`` are channel f's (scaled) parameters."""
        return [cls(joint.bins, p, joint.t, joint.alt_ft, joint.Y[:, f], joint.d_nm,
                    joint.X0[:, f], joint.t0, joint=joint, channel=f)
                for f, p in enumerate(params)]

    # --- consistency (core.wind.consistency) ---------------------------------------------------

    def innovations(self) -> Innovations:
        """NIS, its 95 % χ² bounds and log N(e; 0, S) of every second with data."""
        j = self.joint
        lo, hi = chi2_bounds(j.m_steps)
        return Innovations(self.k_steps, self.t0 + self.k_steps.astype(float), j.m_steps,
                           j.nis[:, self.channel], lo, hi, j.log_lik[:, self.channel])

    def consistency(self) -> Consistency:
        """The run's mean NIS/m, share inside the 95 % bounds and total log-likelihood."""
        return self.innovations().summary()

    # --- reading the run ---------------------------------------------------------------------

    def _last_update(self, k: int) -> int:
        """Index of the last update step at or before second k (-1 before the first)."""
        return int(np.searchsorted(self.k_steps, k, side="right")) - 1

    def state_at(self, k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Posterior x(k|k) and diagonal of P(k|k) at second k (may be past the last data)."""
        x, var = self.states_at(np.array([k]))
        return x[0], var[0]

    def states_at(self, k: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """x(k|k) (len(k), n) and the diagonal of P(k|k) (len(k), n) at many seconds."""
        k = np.asarray(k, dtype=np.int64)
        s = np.searchsorted(self.k_steps, k, side="right") - 1
        before = s < 0
        sc = np.maximum(s, 0)
        x = self.xs[sc].copy()
        var = self.joint.var_steps[sc] * self.scale
        gap = (k - self.k_steps[sc]).astype(float)
        var = var + gap[:, None] * self.params.q
        x[before] = self.x0
        var[before] = self.params.p0 + (k[before, None] + 1) * self.params.q
        return x, var

    def snapshot(self, k: int) -> WindSnapshot:
        """The immutable record of second k (0 <= k): its update step replayed from the
        checkpoint before it (:meth:`JointRun.replay`; :meth:`update_snapshots` for all)."""
        if k < 0:
            raise IndexError(f"second {k} is before the first observation")
        s = self._last_update(k)
        return self._snapshot(k, s, self.joint.replay(s) if s >= 0 else None)

    def update_snapshots(self) -> Iterator[WindSnapshot]:
        """The snapshot of every second with data, in order, in one pass over the run."""
        for s, step in enumerate(self.joint.replay_all()):
            yield self._snapshot(int(self.k_steps[s]), s, step)

    def _snapshot(self, k: int, s: int, step: tuple[NDArray[np.float64], ...] | None
                  ) -> WindSnapshot:
        """Second k from update step s (the last at or before k) and its replay ``step``."""
        n, q = self.bins.n, self.params.q
        has_data = s >= 0 and int(self.k_steps[s]) == k
        prev = s - 1 if has_data else s
        before, after, T, S = step if step is not None else (None, None, None, None)
        if prev >= 0:
            M_prev = before if has_data else after
            assert M_prev is not None
            x_prev, P_prev = self.xs[prev], M_prev[:, :n] * self.scale
            k_prev = int(self.k_steps[prev])
        else:
            x_prev, P_prev, k_prev = self.x0, np.eye(n) * self.params.p0, -1
        P_prior = P_prev + np.eye(n) * (k - k_prev) * q  # eq. (12)
        empty = np.zeros(0)
        if not has_data:
            return WindSnapshot(
                k=k, t=self.t0 + k, x_prior=frozen(x_prev), P_prior=frozen(P_prior),
                x=frozen(x_prev), P=frozen(P_prior), obs=np.zeros(0, dtype=np.intp),
                alt_ft=empty, y=empty, d_nm=empty, C=np.zeros((0, n)), y_hat=empty, e=empty,
                R=empty, S=np.zeros((0, 0)), K=np.zeros((n, 0)))
        assert after is not None and T is not None and S is not None
        lo, hi = self.joint.bounds[s], self.joint.bounds[s + 1]
        C = self.joint.c_rows(lo, hi)
        K = np.linalg.solve(S, T[:, :n]).T  # eq. (14): P Cᵀ S⁻¹ (S symmetric)
        return WindSnapshot(
            k=k, t=self.t0 + k, x_prior=frozen(x_prev), P_prior=frozen(P_prior),
            x=frozen(self.xs[s]), P=frozen(after[:, :n] * self.scale), obs=np.arange(lo, hi),
            alt_ft=frozen(self.alt_ft[lo:hi]), y=frozen(self.y[lo:hi]),
            d_nm=frozen(self.d_nm[lo:hi]), C=frozen(C),
            y_hat=frozen(C @ x_prev + (self.joint.bias_prior[lo:hi, self.channel]  # eq. (8)
                                        if self.joint.slots is not None else 0.0)),
            e=frozen(T[:, n + self.channel]), R=frozen(self.r[lo:hi]),
            S=frozen(S * self.scale), K=frozen(K))

    def snapshots(self, k_end: int | None = None) -> Iterator[WindSnapshot]:
        """Every second from 0 to ``k_end`` (default: the last second with data), in one pass."""
        last = self.n_steps - 1 if k_end is None else k_end
        steps = self.joint.replay_all()
        s, step = -1, None
        for k in range(last + 1):
            while s + 1 < len(self.k_steps) and int(self.k_steps[s + 1]) <= k:
                s, step = s + 1, next(steps)
            yield self._snapshot(k, s, step)
