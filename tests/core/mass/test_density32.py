"""The particles' float32 air density (core.mass.density32) against the float64 atmosphere."""

from __future__ import annotations

import numpy as np
import pytest

from core.mass import density32, dynamics
from core.mass.dynamics import PointMassState, acceleration
from core.mass.performance import air_density, performance

F32 = np.float32
Z = np.linspace(-5000.0, 20000.0, 1_000_001).astype(F32)  # both ISA layers, every ~2.5 cm


@pytest.mark.parametrize("dT", [0.0, 15.0, -25.0])
def test_within_6e7_of_the_float64_density(dT: float) -> None:
    got = density32.particle_density(Z, dT).astype(np.float64)
    want = air_density(Z.astype(np.float64), dT)
    assert np.max(np.abs(got / want - 1.0)) < 6e-7


def test_altitudes_outside_are_clamped_to_the_edges() -> None:
    z = np.array([-9000.0, -5000.0, 20000.0, 31000.0, np.float32(1e30)], dtype=F32)
    rho = density32.particle_density(z, 0.0)
    assert rho[0] == rho[1] and rho[2] == rho[3] == rho[4]
    assert np.isfinite(rho).all()


@pytest.mark.skipif(density32.numba is None, reason="numba is not installed")
@pytest.mark.parametrize("dT", [0.0, 7.5, -20.0])
def test_the_compiled_density_gives_the_same_bits(dT: float) -> None:
    z = np.concatenate([Z, np.array([-6000.0, 11000.0, 25000.0], dtype=F32)])
    np.testing.assert_array_equal(density32.compiled_density(z, dT).view(np.uint32),
                                  density32.particle_density(z, dT).view(np.uint32))


def test_float32_particles_take_it_and_float64_states_the_atmosphere(monkeypatch) -> None:
    """The numpy step's acceleration uses this density for float32 particles (as the compiled
    pass does) and keeps ``air_density`` for float64 states (the EKF's differences)."""
    perf = performance("B737")
    n = 5

    def state(dtype: type) -> PointMassState:
        return PointMassState(
            mass_kg=np.full(n, 60000.0, dtype), eta=np.full(n, 0.95, dtype),
            x_m=np.zeros(n, dtype), y_m=np.zeros(n, dtype),
            z_m=np.linspace(300.0, 9000.0, n).astype(dtype),
            vax_ms=np.full(n, 120.0, dtype), vay_ms=np.full(n, 30.0, dtype),
            vz_ms=np.full(n, 8.0, dtype), vwx_ms=np.zeros(n, dtype), vwy_ms=np.zeros(n, dtype))

    calls: list[np.dtype] = []

    def spy(z: np.ndarray, dT: float) -> np.ndarray:
        calls.append(z.dtype)
        return density32.particle_density(z, dT)

    monkeypatch.setattr(dynamics, "particle_density", spy)
    a32 = acceleration(state(np.float32), perf)[0]
    a64 = acceleration(state(np.float64), perf)[0]
    assert calls == [np.dtype(np.float32)]
    assert a32.dtype == np.float32 and a64.dtype == np.float64
    np.testing.assert_allclose(a32, a64, rtol=2e-4, atol=2e-6)
