"""Is the filter's own uncertainty believable? Innovation consistency of a wind filter run.

For a linear-Gaussian model with the right Q and R, the innovation of second k is
e(k) ~ N(0, S(k)) (eq. 9 and 13), independent from second to second. Hence per second with data:

* NIS(k) = eᵀ S⁻¹ e, χ² distributed with m(k) degrees of freedom (m reports that second):
  its mean is m, and it lies inside the two-sided 95 % bounds χ²_m(0.025)..χ²_m(0.975) in 95 %
  of the seconds;
* log N(e; 0, S) = −½ (NIS + log det S + m log 2π), whose sum over the run is the innovation
  (prediction-error) log-likelihood of the noise settings, log p(y₁..y_K | R_alt, α, Q).

Over a run: ``nis_mean`` = mean of NIS/m (≈ 1 when consistent; well above 1: the filter is
overconfident, R or Q too small; below 1: too cautious), ``nis_inside_95`` the share of seconds
inside their bounds, ``log_likelihood`` the sum.

The first seconds are part of it: the power-law start with its large P0 gives a small NIS there.
Direction innovations are the wrapped ones (±180°).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.special import gammaincinv

LEVEL = 0.95


def chi2_bounds(m: NDArray[np.int64], level: float = LEVEL
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Two-sided ``level`` bounds of a χ² variable with ``m`` degrees of freedom."""
    m = np.asarray(m, dtype=np.int64)
    uniq, inv = np.unique(m, return_inverse=True)
    tail = (1.0 - level) / 2.0
    lo, hi = (_chi2_ppf(p, uniq) for p in (tail, 1.0 - tail))
    return lo[inv].reshape(m.shape), hi[inv].reshape(m.shape)


def _chi2_ppf(p: float, df: NDArray[np.int64]) -> NDArray[np.float64]:
    """``scipy.stats.chi2.ppf(p, df)``, as it computes it (2 P⁻¹(df/2, p)), NaN where df <= 0:
    without loading scipy.stats, a fifth of a second of every command's start."""
    with np.errstate(invalid="ignore"):
        out = 2.0 * gammaincinv(df / 2.0, p)
    return np.where(df > 0, out, np.nan)


@dataclass(frozen=True)
class Consistency:
    """A run's consistency in three numbers (see the module docstring)."""

    nis_mean: float  # mean over seconds with data of NIS / m
    nis_inside_95: float  # share of those seconds with NIS inside its 95 % bounds
    log_likelihood: float  # Σ log N(e; 0, S)
    n_seconds: int  # seconds with data

    def to_json(self) -> dict[str, float]:
        return {"nis_mean": round(self.nis_mean, 5), "nis_inside_95": round(self.nis_inside_95, 5),
                "log_likelihood": round(self.log_likelihood, 4), "seconds": self.n_seconds}


@dataclass(frozen=True)
class Innovations:
    """Per second with data of one filter: what the NIS plot draws."""

    k: NDArray[np.int64]  # seconds since the run's t0
    t: NDArray[np.float64]  # unix s at the start of the second
    m: NDArray[np.int64]  # reports that second
    nis: NDArray[np.float64]  # eᵀ S⁻¹ e
    lower: NDArray[np.float64]  # χ²_m(0.025)
    upper: NDArray[np.float64]  # χ²_m(0.975)
    log_lik: NDArray[np.float64]  # log N(e; 0, S)

    @property
    def inside(self) -> NDArray[np.bool_]:
        return (self.nis >= self.lower) & (self.nis <= self.upper)

    def summary(self) -> Consistency:
        return Consistency(float(np.mean(self.nis / self.m)), float(np.mean(self.inside)),
                           float(np.sum(self.log_lik)), len(self.k))

    def running(self, window_s: float = 300.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Mean of NIS/m and inside share over the seconds with data in the last ``window_s``."""
        ratio = np.cumsum(np.concatenate([[0.0], self.nis / self.m]))
        ins = np.cumsum(np.concatenate([[0.0], self.inside.astype(float)]))
        start = np.searchsorted(self.k, self.k - window_s, side="right")
        stop = np.arange(1, len(self.k) + 1)
        count = stop - start
        return (ratio[stop] - ratio[start]) / count, (ins[stop] - ins[start]) / count
