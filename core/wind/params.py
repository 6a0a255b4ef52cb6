"""The noise parameters of one wind filter (eq. 10, 12) and its initial profile (eq. 1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

POWER_LAW_P = 1.0 / 7.0  # eq. (1), neutral atmosphere
MIN_REFERENCE_FT = 100.0  # eq. (1) needs h0 > 0; a lower first report is taken at 100 ft


@dataclass(frozen=True)
class WindFilterParams:
    """Noise parameters of one filter, in the squared unit of its state per the stated unit."""

    r_alt: float = 25.0  # R_alt, eq. (10): variance of a report on the own track
    alpha: float = 0.5  # α, eq. (10): variance added per NM of distance from the own track
    q: float = 0.001  # Q = q·I, eq. (12): variance added per second
    p0: float = 100.0  # initial P = p0·I ("set high", III.A)
    wrap: bool = False  # angles: wrap innovations to ±180°
    bias_var: float = 0.0  # per-aircraft bias, stationary variance (0: off, the paper)
    bias_tau_s: float = 600.0  # per-aircraft bias, correlation time (AR(1))

    def __post_init__(self) -> None:
        if not self.bias_tau_s > 0:
            raise ValueError(f"bias_tau_s must be > 0, got {self.bias_tau_s}")
        for name in ("r_alt", "alpha", "q", "p0", "bias_var"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be a finite number, got {getattr(self, name)}")
        for name in ("alpha", "q", "bias_var"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not self.r_alt > 0:
            # R = R_alt + α·d is 0 for a report on the own track (d = 0): two such reports in
            # one second at one altitude, or one once P has shrunk, make S singular (eq. 13)
            raise ValueError(f"R_alt must be above 0, got {self.r_alt:g}: a report on the own "
                             f"track would have R = 0 and S = C P Cᵀ + R could be singular")
        if not self.p0 > 0:
            raise ValueError(f"p0 must be > 0, got {self.p0}")

    def scaled(self, factor: float, *, wrap: bool) -> WindFilterParams:
        """The same parameters in another unit: every variance multiplied by ``factor``."""
        return WindFilterParams(self.r_alt * factor, self.alpha * factor, self.q * factor,
                                self.p0 * factor, wrap, self.bias_var * factor, self.bias_tau_s)


def power_law(alt_ft: NDArray[np.float64], v0: float, h0_ft: float,
              p: float = POWER_LAW_P) -> NDArray[np.float64]:
    """Eq. (1): V = V0 (h / h0)^p, the initial profile through (h0, V0)."""
    h0 = max(float(h0_ft), MIN_REFERENCE_FT)
    return v0 * (np.maximum(alt_ft, 0.0) / h0) ** p
