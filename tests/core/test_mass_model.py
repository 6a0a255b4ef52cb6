"""Point-mass dynamics, performance, noise models (Sun et al. eq. 15–28)."""

from __future__ import annotations

import numpy as np
import openap
import pytest

from core.errors import ParameterError
from core.mass.dynamics import TABLE_IV as B737_AR_NO_NOISE
from core.mass.dynamics import PointMassState, fit_ar1, propagate
from core.mass.noise import NOISE_MODELS, auto_noise_name, noise_model
from core.mass.performance import isa_density, performance
from core.units import FT, G0, KT

B737 = performance("B737")


def _state(**kw: float) -> PointMassState:
    base = dict(mass_kg=60000.0, eta=0.96, x_m=100.0, y_m=-50.0, z_m=2000.0, vax_ms=140.0,
                vay_ms=10.0, vz_ms=12.0, vwx_ms=3.0, vwy_ms=-2.0)
    base.update(kw)
    return PointMassState(**{k: np.array([v]) for k, v in base.items()})


def test_one_step_by_hand() -> None:
    s = _state()
    dt = 1.0
    # by hand, eq. 21–26
    rho = 1.225 * (1 - 0.0065 * 2000.0 / 288.15) ** (9.80665 / (287.05287 * 0.0065) - 1)
    va = np.hypot(140.0, 10.0)
    v = np.sqrt(va ** 2 + 12.0 ** 2)  # eq. 26
    q = 0.5 * rho * v ** 2 * B737.wing_area_m2
    drag = q * B737.cd0 + B737.k * (60000.0 * G0) ** 2 / q  # eq. 24–25
    thrust = float(B737.climb_thrust(np.array([2000.0]), np.array([v]))[0])
    a = (0.96 * thrust - drag) / 60000.0 - G0 * 12.0 / v  # eq. 21
    psi = np.arctan2(140.0, 10.0)  # eq. 22
    new = propagate(s, B737, B737_AR_NO_NOISE, dt)
    assert new.x_m[0] == pytest.approx(100.0 + (140.0 + 3.0) * dt)  # eq. 15
    assert new.y_m[0] == pytest.approx(-50.0 + (10.0 - 2.0) * dt)
    assert new.z_m[0] == pytest.approx(2000.0 + 12.0 * dt)  # eq. 16
    assert new.vax_ms[0] == pytest.approx(140.0 + a * np.sin(psi) * dt, rel=1e-12)  # eq. 17
    assert new.vay_ms[0] == pytest.approx(10.0 + a * np.cos(psi) * dt, rel=1e-12)
    assert new.vz_ms[0] == pytest.approx(0.9989 * 12.0)  # eq. 18, no noise
    assert new.vwx_ms[0] == pytest.approx(1.0005 * 3.0)  # eq. 19
    assert new.vwy_ms[0] == pytest.approx(1.0009 * -2.0)
    assert new.mass_kg[0] == 60000.0 and new.eta[0] == 0.96  # eq. 13–14
    assert 0.0 < a < 1.0  # a climbing 737 at 60 t still accelerates a little


def test_ar_noise_scaled_by_sigma() -> None:
    s = _state()
    one = np.array([1.0])
    new = propagate(s, B737, B737_AR_NO_NOISE, 1.0, one, one, -one)
    assert new.vz_ms[0] == pytest.approx(0.9989 * 12.0 + 0.3687)
    assert new.vwy_ms[0] == pytest.approx(1.0009 * -2.0 - 0.2084)


def test_float32_matches_float64() -> None:
    s64 = _state()
    s32 = PointMassState(**{k: v.astype(np.float32) for k, v in s64.__dict__.items()})
    a = propagate(s64, B737, B737_AR_NO_NOISE, 1.0)
    b = propagate(s32, B737, B737_AR_NO_NOISE, 1.0)
    assert b.vax_ms.dtype == np.float32
    assert b.vax_ms[0] == pytest.approx(a.vax_ms[0], abs=1e-4)


def test_thrust_table_follows_openap() -> None:
    rng = np.random.default_rng(1)
    alt_ft = rng.uniform(2000, 38000, 300)
    tas_kt = rng.uniform(150, 480, 300)
    ref = openap.Thrust("b737").climb(tas=tas_kt, alt=alt_ft, roc=1500)
    mine = B737.climb_thrust(alt_ft * FT, tas_kt * KT)
    assert np.max(np.abs(mine / ref - 1)) < 0.03


def test_isa_density_against_openap() -> None:
    z = np.array([0.0, 1000.0, 5000.0, 11000.0, 13000.0])
    # openap's gas constant differs in the 5th digit: 3e-4 at 13 km
    assert np.allclose(isa_density(z), openap.aero.density(z), rtol=5e-4)


def test_fast_and_general_thrust_paths_agree() -> None:
    z = np.full(1000, 1000.0, dtype=np.float32) + np.linspace(0, 5, 1000, dtype=np.float32)
    v = np.full(1000, 150.0, dtype=np.float32)
    one_cell = B737.climb_thrust(z, v)
    wide = B737.climb_thrust(np.append(z, 9000.0).astype(np.float32), np.append(v, 150.0)
                             .astype(np.float32))[:-1]
    assert np.allclose(one_cell, wide, rtol=1e-5)


def test_types_any_case_and_unknown() -> None:
    assert performance("b737") is performance("B737")
    assert performance("c550").oew_kg == 3655 and performance("A320").mtow_kg == 78000
    with pytest.raises(ParameterError, match=r"unknown aircraft type 'B7X7'.*B737.*C550"):
        performance("B7X7")


def test_noise_models_are_eq_28() -> None:
    expect = {
        "n1": (1.5, 1.5, 2, 0.15, 0.15, 0.23, 0.25, 0.25),
        "n2": (5, 5, 7.5, 0.5, 0.5, 0.76, 0.75, 0.75),
        "n3": (15, 15, 22.5, 1.5, 1.5, 2.28, 2.25, 2.25),
        "n4": (48, 48, 68, 5, 5, 7.62, 7.5, 7.5),
    }
    for name, sig in expect.items():
        assert np.array_equal(NOISE_MODELS[name].covariance, np.diag(np.square(sig)))


def test_auto_rule() -> None:
    assert auto_noise_name(11, 4) == "n1"
    assert auto_noise_name(10, 3) == "n2"
    assert auto_noise_name(9, 1) == "n4"  # the noisier of n3 (NACp 9) and n4 (NACv 1)
    assert auto_noise_name(12, None) == "n1"
    assert auto_noise_name(None, 2) == "n3"
    assert auto_noise_name(5, None) == "n4"
    assert auto_noise_name(None, float("nan")) == "n3"  # neither known: rule of thumb
    assert noise_model("auto", 10, 3).name == "n2"
    with pytest.raises(ParameterError, match="n5"):
        noise_model("n5")


def test_fit_ar1_recovers_parameters() -> None:
    rng = np.random.default_rng(3)
    chi = np.empty(20000)
    chi[0] = 5.0
    for k in range(1, chi.size):
        chi[k] = 0.99 * chi[k - 1] + 0.3 * rng.standard_normal()
    alpha, sigma = fit_ar1(chi)
    assert alpha == pytest.approx(0.99, abs=0.003)
    assert sigma == pytest.approx(0.3, rel=0.03)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_hinge_thrust_path_equals_gathered_bilinear(dtype) -> None:
    """A cloud over 2×2 cells (hinge form, no gathers) against the table read cell by cell."""
    rng = np.random.default_rng(11)
    # 1981 m and 143.9 m/s sit near the 6,500 ft and 250 kt nodes: 2 × 2 cells
    z = (1981.0 + 8.0 * rng.uniform(-1, 1, 5000)).astype(dtype)
    v = (143.9 + 1.0 * rng.uniform(-1, 1, 5000)).astype(dtype)
    fz = z.astype(float) / (500.0 * FT)
    fv = (v.astype(float) - 60.0 * KT) / (10.0 * KT)
    assert np.unique(fz.astype(int)).size == 2 and np.unique(fv.astype(int)).size == 2
    iz, iv = fz.astype(int), fv.astype(int)
    dz, dv = fz - iz, fv - iv
    t = B737.thrust_table_n
    ref = ((1 - dz) * (1 - dv) * t[iz, iv] + (1 - dz) * dv * t[iz, iv + 1]
           + dz * (1 - dv) * t[iz + 1, iv] + dz * dv * t[iz + 1, iv + 1])
    got = B737.climb_thrust(z, v)
    assert got.dtype == dtype
    assert np.allclose(got, ref, rtol=2e-6 if dtype == np.float32 else 1e-12)
