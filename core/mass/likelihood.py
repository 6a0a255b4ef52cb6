"""The weight of a particle: log p(y | x) of eq. 39 with the diagonal Σ_n of eq. 38."""

from __future__ import annotations

import numpy as np

from core.mass.dynamics import PointMassState
from core.mass.noise import Observable
from core.mass.params import DTYPE


def log_likelihood(p: PointMassState, y: np.ndarray, var: np.ndarray) -> np.ndarray:
    """log p(y | x) up to a constant, eq. 39 with diagonal Σ (eq. 38); NaN entries of y skipped.

    ``y`` is relative to the state's origin; returns float32 (N,).
    """
    predictions = (p.x_m, p.y_m, p.z_m, None, None, p.vz_ms, p.vwx_ms, p.vwy_ms)  # Observable
    out = np.zeros(len(p), dtype=DTYPE)
    r = np.empty(len(p), dtype=DTYPE)
    for j in Observable:
        if not np.isfinite(y[j]):
            continue
        scale = DTYPE(np.sqrt(0.5 / var[j]))  # eq. 39: −½ rᵀ Σ⁻¹ r, Σ diagonal
        if j == Observable.VGX:
            np.add(p.vax_ms, p.vwx_ms, out=r)  # eq. 34
            r -= DTYPE(y[j])
            r *= scale
        elif j == Observable.VGY:
            np.add(p.vay_ms, p.vwy_ms, out=r)  # eq. 34
            r -= DTYPE(y[j])
            r *= scale
        else:  # eq. 32, 33, 35, 36
            predicted = predictions[j]
            assert predicted is not None
            np.multiply(predicted, scale, out=r)
            r -= DTYPE(y[j] * scale)
        np.square(r, out=r)
        out -= r
    return out
