"""Point-mass dynamics, performance, noise models (Sun et al. eq. 15–28)."""

from __future__ import annotations

import numpy as np
import openap
import pytest

from core.errors import ParameterError
from core.mass.dynamics import TABLE_IV as B737_AR_NO_NOISE
from core.mass.dynamics import PointMassState, fit_ar1, propagate
from core.mass.noise import NOISE_MODELS, auto_noise_name, noise_model
from core.mass.performance import air_density, isa_density, performance
from core.units import FPM, FT, G0, KT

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
    thrust = float(openap.Thrust("b737").climb(tas=v / KT, alt=2000.0 / FT, roc=12.0 / FPM))
    a = (0.96 * thrust - drag) / 60000.0 - G0 * 12.0 / v  # eq. 21
    psi = np.arctan2(140.0, 10.0)  # eq. 22
    new = propagate(s, B737, B737_AR_NO_NOISE, dt)
    assert new.x_m[0] == pytest.approx(100.0 + (140.0 + 3.0) * dt)  # eq. 15
    assert new.y_m[0] == pytest.approx(-50.0 + (10.0 - 2.0) * dt)
    assert new.z_m[0] == pytest.approx(2000.0 + 12.0 * dt)  # eq. 16
    # the thrust table is within 0.1 % of openap: a to ~1e-5 m/s²
    assert new.vax_ms[0] == pytest.approx(140.0 + a * np.sin(psi) * dt, abs=1e-4)  # eq. 17
    assert new.vay_ms[0] == pytest.approx(10.0 + a * np.cos(psi) * dt, abs=1e-4)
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


@pytest.mark.parametrize("typecode", ["B737", "A320", "C550"])
def test_thrust_table_within_one_percent_of_openap_off_grid(typecode: str) -> None:
    """Random (alt, TAS, roc, dT) points, none on the grid, against openap's own calls."""
    perf, thrust = performance(typecode), openap.Thrust(typecode.lower())
    rng = np.random.default_rng(1)
    n = 400
    alt_ft = rng.uniform(0, 41000, n)
    tas_kt = rng.uniform(120, 500, n)
    roc_fpm = rng.uniform(0, 5000, n)
    dT = rng.uniform(-20, 15, n)
    ref = thrust.climb(tas=tas_kt, alt=alt_ft, roc=roc_fpm, dT=dT)
    mine = np.array([perf.climb_thrust(np.array([a * FT]), np.array([v * KT]),
                                       np.array([r * FPM]), d)[0]
                     for a, v, r, d in zip(alt_ft, tas_kt, roc_fpm, dT, strict=True)])
    assert np.max(np.abs(mine / ref - 1)) < 0.01
    # one temperature for a whole cloud, float32 as in the filter
    cloud = perf.climb_thrust((alt_ft * FT).astype(np.float32),
                              (tas_kt * KT).astype(np.float32),
                              (roc_fpm * FPM).astype(np.float32), 7.0)
    assert cloud.dtype == np.float32
    assert np.max(np.abs(cloud / thrust.climb(tas=tas_kt, alt=alt_ft, roc=roc_fpm, dT=7.0)
                         - 1)) < 0.01
    low_alt, low_tas = rng.uniform(0, 5000, n), rng.uniform(60, 220, n)
    takeoff = perf.climb_thrust(low_alt * FT, low_tas * KT, 0.0, 5.0, takeoff=True)
    assert np.max(np.abs(takeoff / thrust.takeoff(tas=low_tas, alt=low_alt, dT=5.0) - 1)) < 0.01


def test_thrust_jump_at_30000_ft_is_kept() -> None:
    """openap's thrust jumps by ~4 % at 30,000 ft: the table's double node keeps it."""
    thrust = openap.Thrust("b737")
    alt_ft = np.array([29990.0, 30000.0, 30010.0, 30250.0])
    ref = thrust.climb(tas=np.full(4, 450.0), alt=alt_ft, roc=np.full(4, 1500.0))
    mine = B737.climb_thrust(alt_ft * FT, np.full(4, 450.0 * KT), 1500.0 * FPM)
    assert abs(ref[2] / ref[1] - 1) > 0.03
    assert np.allclose(mine, ref, rtol=2e-3)


def test_thrust_rises_with_climb_rate_and_falls_with_heat() -> None:
    z, v = np.array([1500.0]), np.array([140.0])
    slow, fast = B737.climb_thrust(z, v, 1500 * FPM), B737.climb_thrust(z, v, 3000 * FPM)
    hot = B737.climb_thrust(z, v, 1500 * FPM, 15.0)
    assert 1.02 < fast[0] / slow[0] < 1.06
    assert hot[0] < slow[0]


def test_air_density_from_the_real_temperature() -> None:
    z = np.array([0.0, 1000.0, 5000.0, 11000.0, 13000.0])
    # openap's gas constant differs in the 5th digit: 3e-4 at 13 km
    assert np.allclose(isa_density(z), openap.aero.density(z), rtol=5e-4)
    # at the pressure of the barometric altitude: p / (R T) with T = ISA + 15 K
    p = openap.aero.pressure(z)
    t = openap.aero.temperature(z) + 15.0
    assert np.allclose(air_density(z, 15.0), p / (287.05287 * t), rtol=5e-4)


def test_one_cell_and_gathered_thrust_paths_agree() -> None:
    z = np.full(1000, 1000.0, dtype=np.float32) + np.linspace(0, 5, 1000, dtype=np.float32)
    v = np.full(1000, 150.0, dtype=np.float32)
    vz = np.full(1000, 11.0, dtype=np.float32)
    one_cell = B737.climb_thrust(z, v, vz, 3.0)
    wide = B737.climb_thrust(np.append(z, 9000.0).astype(np.float32),
                             np.append(v, 150.0).astype(np.float32),
                             np.append(vz, 2.0).astype(np.float32), 3.0)[:-1]
    assert np.allclose(one_cell, wide, rtol=1e-5)


@pytest.mark.parametrize("flap, gear", [(0.0, False), (10.0, False), (15.0, True)])
def test_drag_polar_matches_openap_nonclean(flap: float, gear: bool) -> None:
    polar = B737.polar(flap, gear)
    m, tas_kt, alt_ft = 55000.0, 170.0, 2000.0
    rho = float(isa_density(np.array([alt_ft * FT]))[0])
    qs = 0.5 * rho * (tas_kt * KT) ** 2 * B737.wing_area_m2
    mine = qs * polar.cd0 + polar.k * (m * G0) ** 2 / qs
    ref = openap.Drag("b737").nonclean(mass=m, tas=tas_kt, alt=alt_ft, flap_angle=flap,
                                       landing_gear=gear)
    assert mine == pytest.approx(float(ref), rel=2e-3)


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


def test_ridge_eta_flies_the_same_acceleration() -> None:
    """Every (m, η) of the ridge gives the same eq. 21 acceleration at that state."""
    from core.mass.dynamics import Conditions, PointMassState, acceleration, ridge_eta

    masses = np.array([45000.0, 55000.0, 65000.0])
    cond = Conditions(dT_k=10.0)
    eta = ridge_eta(masses, B737, 2000.0, 150.0, 12.0, 0.2, cond)
    assert np.all(np.diff(eta) > 0)  # heavier needs more thrust
    n = masses.size
    s = PointMassState(mass_kg=masses, eta=eta, x_m=np.zeros(n), y_m=np.zeros(n),
                       z_m=np.full(n, 2000.0), vax_ms=np.zeros(n),
                       vay_ms=np.full(n, np.sqrt(150.0 ** 2 - 12.0 ** 2)),
                       vz_ms=np.full(n, 12.0), vwx_ms=np.zeros(n), vwy_ms=np.zeros(n))
    _, ay = acceleration(s, B737, cond)
    assert np.allclose(ay, 0.2, atol=1e-9)


def test_ridge_of_cloud_passes_through_its_mean() -> None:
    from core.mass.dynamics import ridge_of_cloud

    rng = np.random.default_rng(0)
    n = 500
    p = PointMassState(mass_kg=rng.normal(60000, 2000, n), eta=rng.normal(0.96, 0.01, n),
                       x_m=np.zeros(n), y_m=np.zeros(n), z_m=np.full(n, 2000.0),
                       vax_ms=np.full(n, 140.0), vay_ms=np.zeros(n), vz_ms=np.full(n, 12.0),
                       vwx_ms=np.zeros(n), vwy_ms=np.zeros(n))
    m, eta = ridge_of_cloud(p, np.ones(n), B737)
    assert m[0] == B737.oew_kg and m[-1] == B737.mtow_kg
    assert np.interp(p.mass_kg.mean(), m, eta) == pytest.approx(p.eta.mean(), abs=2e-3)
