"""Helpers of the particle filter's tests: a wide cloud around a climbing B737, simulated
observations, and the bit-for-bit comparison of two filter passes."""

from __future__ import annotations

import numpy as np

from core.mass.dynamics import STATE_FIELDS, PointMassState
from core.mass.params import Observation
from core.mass.performance import performance

B737 = performance("B737")
N = 4000


def cloud(rng: np.random.Generator, z_spread_m: float = 30.0, z0_m: float = 2000.0,
          n: int = N) -> PointMassState:
    """A cloud of N particles around a climbing B737, wider than a filter's to reach every
    branch: far altitudes (the density series' edge, the stratosphere), odd speeds."""
    f = np.float32
    m = rng.uniform(B737.oew_kg, B737.mtow_kg, n)
    z = z0_m + z_spread_m * rng.standard_normal(n)
    z[:20] = rng.uniform(0.0, 13500.0, 20)  # series edge and beyond 11 km
    return PointMassState(
        mass_kg=m.astype(f), eta=rng.uniform(0.8, 1.1, n).astype(f),
        x_m=rng.normal(0, 50, n).astype(f), y_m=rng.normal(0, 50, n).astype(f),
        z_m=z.astype(f), vax_ms=rng.normal(140, 15, n).astype(f),
        vay_ms=rng.normal(10, 15, n).astype(f), vz_ms=rng.normal(12, 4, n).astype(f),
        vwx_ms=rng.normal(3, 2, n).astype(f), vwy_ms=rng.normal(-2, 2, n).astype(f))


def assert_same(ref, new) -> None:
    """States and log-weights bit for bit; E[h(x)] to rounding (float64 sums against float32
    dots)."""
    for f in STATE_FIELDS:
        a, b = getattr(ref[0], f), getattr(new[0], f)
        assert b.dtype == np.float32
        np.testing.assert_array_equal(b, a, err_msg=f)
    np.testing.assert_array_equal(new[1], ref[1])
    np.testing.assert_allclose(new[2], ref[2], rtol=1e-5, atol=1e-4)


def sim_observations(n: int = 25) -> list[Observation]:
    rng = np.random.default_rng(11)
    t = np.arange(n, dtype=float)
    return [Observation(float(k), 140.0 * k + rng.normal(0, 3), 5.0 * k + rng.normal(0, 3),
                        1800.0 + 12.7 * k + rng.normal(0, 5), 140.0 + rng.normal(0, 0.3),
                        5.0 + rng.normal(0, 0.3), 12.7 + rng.normal(0, 0.5),
                        rng.normal(0, 0.7), rng.normal(0, 0.7)) for k in t]
