"""The particle cloud before and after resampling, read from one step's snapshot.

A snapshot holds a display subsample of the N particles (every k-th) before resampling, their
weights, and the ancestors the core drew for the same slots (indices into all N). When every
one of those ancestors is itself shown (N at most the display size: the usual case in the
lessons) the "after" cloud is exactly the core's: slot i holds particle ``ancestors[i]``.
Otherwise most ancestors are not among the shown particles, and the "after" cloud is the
shown particles resampled with the same scheme (``core.mass.resample``, seeded by the step)
on their renormalised weights: the same operation on the subsample, said so in its title.
A step that did not resample (ESS ≥ r·N with ``resample_below`` = r < 1) keeps its cloud, and
so does the initial cloud (drawn, not yet weighed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from core.mass import FilterParams, MassSnapshot, resample, ridge_of_cloud


@dataclass(frozen=True)
class CloudPair:
    """The shown cloud before resampling, and after: distinct particles and their copies."""

    mass_kg: np.ndarray
    eta: np.ndarray
    weight: np.ndarray  # relative to the heaviest shown particle, in [0, 1]
    after_mass_kg: np.ndarray
    after_eta: np.ndarray
    copies: np.ndarray  # copies of each distinct particle after resampling
    how: str  # "exact", "subsample", "not resampled" or "initial"
    ridge: tuple[np.ndarray, np.ndarray] | None

    @property
    def after_title(self) -> str:
        return {"exact": "after: size = copies",
                "subsample": "after (shown ones resampled): size = copies",
                "not resampled": "after: not resampled (ESS ≥ r·N)",
                "initial": "after: the initial cloud is not resampled"}[self.how]


def _scheme(params: FilterParams | None) -> str:
    return params.resampling if params is not None else "residual"


def cloud_pair(snap: MassSnapshot, params: FilterParams | None) -> CloudPair:
    """Before and after resampling at ``snap``'s step (module docstring)."""
    m = np.asarray(snap.particles.mass_kg, dtype=float)
    eta = np.asarray(snap.particles.eta, dtype=float)
    lw = np.asarray(snap.log_weights, dtype=float)
    w = np.exp(lw - np.max(lw)) if lw.size and np.isfinite(lw).any() else np.ones(m.size)
    w = np.nan_to_num(w)
    shown = np.asarray(snap.display_index)
    anc = np.asarray(snap.ancestors)
    where = {int(g): i for i, g in enumerate(shown)}
    if "resampled" not in snap.extra:  # the initial snapshot: drawn, not weighed
        slots, how = np.arange(m.size), "initial"
    elif not snap.extra["resampled"]:
        slots, how = np.arange(m.size), "not resampled"
    elif anc.size and all(int(a) in where for a in anc):
        slots, how = np.array([where[int(a)] for a in anc]), "exact"
    else:
        rng = np.random.default_rng(int(snap.t) % (2 ** 32))
        slots = np.asarray(resample(_scheme(params), w / w.sum(), rng))
        how = "subsample"
    uniq, copies = np.unique(slots, return_counts=True)
    ridge = None
    extra: dict[str, Any] = snap.extra
    if "perf" in extra and m.size and w.sum() > 0:
        rm, re = ridge_of_cloud(snap.particles, w, extra["perf"], extra["conditions"])
        keep = (re >= eta.min() - 0.05) & (re <= eta.max() + 0.05)
        ridge = (rm[keep], re[keep]) if keep.sum() >= 2 else None
    return CloudPair(m, eta, w, m[uniq], eta[uniq], copies.astype(float), how, ridge)


def ridge_shift_kg(snap: MassSnapshot, thrust_error: float) -> tuple[float, float] | None:
    """Masses on the m–η ridge through the cloud's mean at η·(1 − σ_T) and η·(1 + σ_T): where
    the same climb puts the mass with η that far off; None without the model or off the
    ridge."""
    extra: dict[str, Any] = snap.extra
    if "perf" not in extra or not len(snap.particles):
        return None
    lw = np.asarray(snap.log_weights, dtype=float)
    w = np.nan_to_num(np.exp(lw - np.max(lw)))
    if w.sum() <= 0:
        return None
    rm, re = ridge_of_cloud(snap.particles, w, extra["perf"], extra["conditions"], n=200)
    order = np.argsort(re)
    lo, hi = (float(snap.eta_mean) * (1.0 + s * thrust_error) for s in (-1.0, 1.0))
    if not (re.min() <= lo and hi <= re.max()) or np.any(np.diff(re[order]) <= 0):
        return None
    m_lo, m_hi = np.interp([lo, hi], re[order], rm[order])
    return float(m_lo), float(m_hi)


__all__ = ["CloudPair", "cloud_pair", "ridge_shift_kg"]
