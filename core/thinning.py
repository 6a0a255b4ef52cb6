"""Every k-th item: the one rule for thinning a long array to at most a given size."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def every_kth(n: int, most: int) -> NDArray[np.intp]:
    """Indices 0, k, 2k, ... of n items with k = ⌈n / most⌉: at most ``most`` of them, evenly
    spread, the same indices for the same n."""
    k = max(1, -(-n // max(1, most)))
    return np.arange(0, n, k)
