"""Is the particle filter's noise model believable? Log evidence and predictive coverage.

Both are read off one SIR step (``core.mass.filter.step``), before resampling.

Log evidence (the SIR estimate of log p(y_1:t), Doucet & Johansen 2009, eq. 3 of the paper's
denominator p(y_t | y_1:t−1)): each step adds

    log p̂(y_t | y_1:t−1) = log Σ_i w_{t−1}^i p(y_t | x_t^i),

with w_{t−1} the normalised weights the particles carry into the step (1/N after a resampling,
then it is log mean_i p(y_t | x_t^i)). p(y_t | x) is eq. 39 *with* its normalising constant
(2π)^{−m/2} |Σ|^{−1/2} over the m observed components, so models with different Σ_n (eq. 28)
can be compared. The first observation y_0 is not weighed (the cloud is drawn around it,
``filter.initialise``), so the sum is log p(y_1:T | y_0) under the model. Higher is better; a
difference of a few units between two models is already a strong preference (Kass & Raftery's
"strong" starts at 2 log-units of a Bayes factor ≈ 3).

Predictive coverage: for each observed component j, the predictive distribution of y_t,j is the
mixture Σ_i w_{t−1}^i N(h_j(x_t^i), Σ_jj) of the cloud before the update. Its CDF at the
observation (the probability integral transform, PIT) is F_j(y_j) = Σ_i w^i Φ((y_j − h_j)/σ_j);
y_j lies inside the central 95 % predictive interval exactly when 0.025 ≤ F_j(y_j) ≤ 0.975.
A believable model has about 95 % of components inside; far fewer means the assumed noise
(or the cloud) is too narrow, nearly all means it is too wide. Above ``PIT_MAX_PARTICLES`` the
mixture is taken over every k-th particle (the same stride rule as the display subsample: the
particles are sorted by ancestor after resampling, so the stride is a stratified subsample).
With weights carried into the step (no resampling at the last one), a stride could miss all of
a collapsed cloud's weight; there the subsample is drawn by weight instead (systematic, at the
midpoints of the cumulative weights: deterministic), each drawn particle weighing the same.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.special import ndtr

from core.mass.dynamics import STATE_FIELDS, PointMassState

PIT_MAX_PARTICLES = 16_384  # Monte Carlo error of F_j below 0.004
INSIDE_LOW, INSIDE_HIGH = 0.025, 0.975  # central 95 % interval


@dataclass(frozen=True)
class StepConsistency:
    """One step's share of the evidence and the PIT of each observed component (NaN: none)."""

    log_evidence: float = 0.0  # log p̂(y_t | y_1:t−1); 0 for the initial cloud
    pit: np.ndarray = field(default_factory=lambda: np.full(8, np.nan))

    @property
    def observed(self) -> int:
        return int(np.isfinite(self.pit).sum())

    @property
    def inside(self) -> int:
        p = self.pit[np.isfinite(self.pit)]
        return int(((p >= INSIDE_LOW) & (p <= INSIDE_HIGH)).sum())


def log_normaliser(y: np.ndarray, var: np.ndarray) -> float:
    """log of eq. 39's constant, −½ Σ_j log(2π Σ_jj) over the observed (finite) components."""
    seen = np.isfinite(y)
    return float(-0.5 * np.sum(np.log(2.0 * np.pi * np.asarray(var, dtype=float)[seen])))


def evidence_increment(log_sum_weights: float, y: np.ndarray, var: np.ndarray, n: int,
                       weights_carried: bool) -> float:
    """log Σ_i w_{t−1}^i p(y_t | x^i) from log Σ_i exp(logw_i) of the step (module docstring).

    ``log_sum_weights``: log Σ_i exp(logw_i), logw_i = log p(y_t | x^i) without its constant
    (+ log w_{t−1}^i when the weights were carried, ``weights_carried``; else they were 1/N).
    """
    base = log_sum_weights if weights_carried else log_sum_weights - float(np.log(n))
    return base + log_normaliser(y, var)


def predicted_components(p: PointMassState) -> tuple[np.ndarray, ...]:
    """h(x) of eq. 32–36 per particle, in the order of ``noise.OBSERVABLES``."""
    return (p.x_m, p.y_m, p.z_m, p.vax_ms + p.vwx_ms, p.vay_ms + p.vwy_ms, p.vz_ms,
            p.vwx_ms, p.vwy_ms)


def predictive_pit(prior: PointMassState, y: np.ndarray, var: np.ndarray,
                   w_prev: np.ndarray | None = None,
                   max_particles: int = PIT_MAX_PARTICLES) -> np.ndarray:
    """F_j(y_j) of the predictive mixture for each component (module docstring); NaN if unseen.

    ``y`` in the particles' frame, ``var`` Σ_n's diagonal (+ any extra variance), ``w_prev`` the
    normalised weights carried into the step (None: equal).
    """
    n = len(prior)
    k = max(1, -(-n // max_particles))
    idx: slice | np.ndarray = slice(None, None, k)
    w = None if w_prev is None else np.asarray(w_prev, dtype=np.float64)
    if w is not None and k > 1:  # by weight: every step of the cumulative weight is met
        m = -(-n // k)
        cum = np.cumsum(w)
        idx = np.minimum(np.searchsorted(cum, (np.arange(m) + 0.5) * (cum[-1] / m)), n - 1)
        w = None
    elif w is not None:
        w = w / w.sum()
    out = np.full(8, np.nan)
    sub = PointMassState(**{f: getattr(prior, f)[idx] for f in STATE_FIELDS})  # views or copies
    for j, h in enumerate(predicted_components(sub)):
        if not np.isfinite(y[j]):
            continue
        z = (np.float64(y[j]) - np.asarray(h, dtype=np.float64)) / np.sqrt(var[j])
        cdf = ndtr(z)
        out[j] = float(cdf.mean()) if w is None else float(np.dot(w, cdf))
    return out


def coverage(steps: list[StepConsistency]) -> float | None:
    """Share of observed components inside the 95 % predictive interval over ``steps``."""
    seen = sum(s.observed for s in steps)
    return None if seen == 0 else sum(s.inside for s in steps) / seen
