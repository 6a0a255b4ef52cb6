"""One second of one wind filter, as the tutor, the plots and the tests read it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class WindSnapshot:
    """Everything of one second of one filter, for the tutor, the plots and the tests."""

    k: int  # step number, seconds since t0
    t: float  # unix s at the start of the second
    x_prior: NDArray[np.float64]  # x(k|k-1) = x(k-1|k-1), A = I
    P_prior: NDArray[np.float64]  # P(k|k-1), eq. (12)
    x: NDArray[np.float64]  # x(k|k)
    P: NDArray[np.float64]  # P(k|k)
    obs: NDArray[np.intp]  # indices of the observations used (into the run's inputs)
    alt_ft: NDArray[np.float64]
    y: NDArray[np.float64]  # eq. (5)
    d_nm: NDArray[np.float64]  # distance to the own track, eq. (10)
    C: NDArray[np.float64]  # eq. (6), dense (m, n)
    y_hat: NDArray[np.float64]  # eq. (8)
    e: NDArray[np.float64]  # eq. (9)
    R: NDArray[np.float64]  # eq. (10), diagonal (m,)
    S: NDArray[np.float64]  # eq. (13)
    K: NDArray[np.float64]  # eq. (14)


def frozen(a: NDArray[np.floating]) -> NDArray[np.float64]:
    """A read-only float64 copy (a snapshot's arrays are never changed by their readers)."""
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out
