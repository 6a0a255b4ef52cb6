"""The gentler start of the wind lessons: one bin, then two bins and C, then the covariance P of
the full profile. Every number here comes from the core's own ``predict`` and ``update``
(:mod:`core.wind.step`) or from a run's snapshots; nothing is filtered in the app.

One bin: the core's bins start at 0 ft and need two of them, so the scalar filter is bin 0 of
two bins 500 ft apart with every report at 0 ft (C = [1, 0]). P starts as p₀·I and Q is q·I,
so P stays diagonal and bin 0 is exactly the scalar Kalman filter: P⁻ = P + Q (eq. 12),
K = P⁻/(P⁻ + R) (eq. 13-14), x = x⁻ + K (y − x⁻) (eq. 15), P = (1 − K) P⁻ (eq. 16).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.wind import (
    AltitudeBins,
    WindFilterParams,
    WindFilterRun,
    WindSnapshot,
    predict,
    start_state,
    update,
)

TWO_BINS = AltitudeBins(bin_ft=500.0, top_ft=500.0)  # bins at 0 and 500 ft
STEPS = 8  # reports of the one-bin lesson, one a second


@dataclass(frozen=True)
class LessonNumbers:
    """The learner's own numbers for the one- and two-bin lessons (variances in (m/s)²)."""

    p0: float = 25.0  # initial P
    q: float = 1.0  # Q, added every second
    r: float = 4.0  # R of every report (R_alt; the reports lie on the own track, d = 0)
    report: float = 12.0  # the reported wind speed, m/s
    x0: float = 8.0  # the initial estimate, m/s
    report_alt_ft: float = 200.0  # the two-bin lesson's first report, between 0 and 500 ft

    @property
    def params(self) -> WindFilterParams:
        return WindFilterParams(r_alt=self.r, alpha=0.0, q=self.q, p0=self.p0)


@dataclass(frozen=True)
class ScalarStep:
    """One second of the scalar filter: prior, gain, innovation and posterior."""

    k: int
    x_prior: float
    p_prior: float
    gain: float
    innovation: float
    x: float
    p: float


def scalar_steps(n: LessonNumbers, steps: int = STEPS) -> list[ScalarStep]:
    """``steps`` seconds of the one-bin filter, each with one report of ``n.report`` m/s."""
    params = n.params
    state = start_state(TWO_BINS, params, np.full(TWO_BINS.n, n.x0))
    out = []
    for k in range(steps):
        state = predict(state, params, k)  # eq. (12)
        state, s = update(state, TWO_BINS, params, [0.0], [n.report], [0.0])  # eq. (8)-(16)
        out.append(ScalarStep(k, float(s.x_prior[0]), float(s.P_prior[0, 0]), float(s.K[0, 0]),
                              float(s.e[0]), float(s.x[0]), float(s.P[0, 0])))
    return out


def two_bin_snapshots(n: LessonNumbers) -> tuple[WindSnapshot, WindSnapshot]:
    """Second 0: a report at ``n.report_alt_ft`` between the two bins; second 1: a report on
    the 0 ft bin. Both report ``n.report`` m/s on the own track."""
    params = n.params
    state = start_state(TWO_BINS, params, np.full(TWO_BINS.n, n.x0))
    state = predict(state, params, 0)
    state, first = update(state, TWO_BINS, params, [n.report_alt_ft], [n.report], [0.0])
    state = predict(state, params, 1)
    _, second = update(state, TWO_BINS, params, [0.0], [n.report], [0.0])
    return first, second


def largest_update_second(run: WindFilterRun) -> int | None:
    """The second whose update moved the estimate most: argmax over the seconds with reports
    of maxⱼ |K e|ⱼ = maxⱼ |x(k|k) − x(k|k−1)|ⱼ (eq. 15); None for a run without reports."""
    xs = np.asarray(run.xs, dtype=float)
    if not len(xs):
        return None
    prior = np.vstack([np.asarray(run.x0, dtype=float)[None, :], xs[:-1]])  # A = I (eq. 2)
    move = np.abs(xs - prior).max(axis=1)
    return int(run.k_steps[int(np.argmax(move))])


@dataclass(frozen=True)
class NegativeGain:
    """A bin outside a report's two bins whose gain is negative, and why (eq. 14)."""

    report: int  # index of the report in the second
    bin: int
    gain: float  # K[bin, report]
    pct: float  # (P⁻ Cᵀ)[bin, report]: the covariance of the bin with the predicted report
    lo: int  # the report's lower bin
    p_lo: float  # P⁻[bin, lo]
    p_hi: float  # P⁻[bin, lo + 1]


def negative_gains(snap: WindSnapshot) -> list[NegativeGain]:
    """Every negative gain of the second on a bin the report does not touch, most negative
    first."""
    C, K = np.asarray(snap.C, dtype=float), np.asarray(snap.K, dtype=float)
    P = np.asarray(snap.P_prior, dtype=float)
    pct = P @ C.T
    out = []
    for j in range(C.shape[0]):
        nz = np.flatnonzero(C[j])
        lo = int(nz[0]) if nz.size else 0
        lo = min(lo, C.shape[1] - 2)
        for b in np.flatnonzero(K[:, j] < 0):
            if C[j, b] == 0.0:
                out.append(NegativeGain(j, int(b), float(K[b, j]), float(pct[b, j]), lo,
                                        float(P[b, lo]), float(P[b, lo + 1])))
    return sorted(out, key=lambda g: g.gain)


__all__ = ["STEPS", "TWO_BINS", "LessonNumbers", "NegativeGain", "ScalarStep",
           "largest_update_second", "negative_gains", "scalar_steps", "two_bin_snapshots"]
