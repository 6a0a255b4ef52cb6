"""What one step of the particle filter shows: :class:`MassSnapshot` and its summaries."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.mass.consistency import StepConsistency
from core.mass.dynamics import PointMassState
from core.mass.params import DTYPE


@dataclass(frozen=True)
class MassSnapshot:
    """What one step shows: weighted particles at t before resampling, and their summary."""

    t: float  # s
    display_index: np.ndarray  # which particles of the N are shown (fixed stride)
    particles: PointMassState  # the shown particles (x, y in the global local frame)
    log_weights: np.ndarray  # normalised log w of the shown particles (log Σ_all w = 0)
    ancestors: np.ndarray  # ancestors drawn for the shown slots (indices into the N)
    ess: float  # effective sample size, 1/Σw²
    n: int  # number of particles
    mass_mean_kg: float
    mass_std_kg: float
    eta_mean: float
    eta_std: float
    predicted: np.ndarray  # E[h(x_t)] of the prior, (8,) indexed by noise.Observable
    observed: np.ndarray  # y_t (8,)
    extra: dict[str, object] = field(default_factory=dict)
    consistency: StepConsistency = field(default_factory=StepConsistency)  # core.mass.consistency


def weighted_mean_std(w32: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """Weighted mean (eq. 8) and standard deviation, float32 dots on centred values."""
    mean = float(np.dot(w32, values))  # eq. 8
    d = values - DTYPE(mean)
    np.square(d, out=d)
    return mean, float(np.sqrt(max(float(np.dot(w32, d)), 0.0)))


def predicted_observation(p: PointMassState, w: np.ndarray | None = None) -> np.ndarray:
    """E[h(x_t)] over the prior (before y_t is weighed; weights w_{t−1}, None: equal), eq. 8."""
    def mean(a: np.ndarray) -> float:
        return float(a.mean(dtype=np.float64)) if w is None else float(np.dot(w, a))

    vwx, vwy = mean(p.vwx_ms), mean(p.vwy_ms)
    return np.array([mean(p.x_m), mean(p.y_m), mean(p.z_m), mean(p.vax_ms) + vwx,
                     mean(p.vay_ms) + vwy, mean(p.vz_ms), vwx, vwy])
