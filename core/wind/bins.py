"""Altitude bins of the wind state and the two-weight interpolation of in 't Veld et al.

Eq. (4): the state holds one wind value per bin, 0 ft to the top in steps of the bin width.
Eq. (6)-(7): an observation at altitude h between bins h_i and h_{i+1} gets the weights
``1 - (h - h_i)/Δh`` on bin i and ``(h - h_i)/Δh`` on bin i+1 (1700 ft: 0.6 on 1500 ft, 0.4 on
2000 ft). III.B: the profile at any altitude is the same linear interpolation of the state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class AltitudeBins:
    """Bin centres ``0, Δh, 2Δh, ..., top`` (ft)."""

    bin_ft: float = 500.0
    top_ft: float = 10000.0

    def __post_init__(self) -> None:
        if not self.bin_ft > 0:
            raise ValueError(f"bin width must be positive, got {self.bin_ft}")
        if not self.top_ft >= self.bin_ft:
            raise ValueError(f"top ({self.top_ft} ft) must be at least one bin ({self.bin_ft} ft)")

    @property
    def altitude_ft(self) -> NDArray[np.float64]:
        n = int(np.floor(self.top_ft / self.bin_ft + 1e-9)) + 1
        return np.arange(n, dtype=float) * self.bin_ft

    @property
    def n(self) -> int:
        return len(self.altitude_ft)

    def contains(self, alt_ft: ArrayLike) -> NDArray[np.bool_]:
        """Whether each altitude lies within the bins (observations outside are not used)."""
        h = np.asarray(alt_ft, dtype=float)
        return (h >= 0.0) & (h <= self.altitude_ft[-1])

    def weights(self, alt_ft: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
        """Lower bin index i and upper weight w for each altitude (eq. 6-7).

        Row j of C is ``1 - w[j]`` at column ``i[j]`` and ``w[j]`` at ``i[j] + 1``; altitudes
        outside the bins are clamped to the end bins.
        """
        h = np.clip(np.asarray(alt_ft, dtype=float), 0.0, self.altitude_ft[-1])
        i = np.minimum(np.floor(h / self.bin_ft).astype(np.intp), self.n - 2)
        w = (h - i * self.bin_ft) / self.bin_ft  # eq. (7): distance above the lower bin
        return i, w

    def c_matrix(self, alt_ft: ArrayLike) -> NDArray[np.float64]:
        """The dense weighing matrix C (m × n) of eq. (6), for display and tests."""
        i, w = self.weights(alt_ft)
        c = np.zeros((len(i), self.n))
        flat = np.arange(len(i)) * self.n + i  # row-major index of (row, i)
        c.flat[flat] = 1.0 - w
        c.flat[flat + 1] = w  # column i + 1, always distinct from column i
        return c

    def interpolate(self, x: NDArray[np.float64], alt_ft: ArrayLike) -> NDArray[np.float64]:
        """Profile value(s) at any altitude: III.B linear interpolation of the state ``x``.

        ``x`` may be (n,) or (..., n); the result has the shape of ``alt_ft`` (with leading dims).
        """
        i, w = self.weights(alt_ft)
        x = np.asarray(x)
        return x[..., i] * (1.0 - w) + x[..., i + 1] * w
