"""Aircraft performance for the point-mass model of Sun et al. (eq. 21–25), from openap 2.6.

The paper takes its performance from BADA 3 (licensed); this module takes the open openap data:
OEW and MTOW (kg), wing area S (m²), the clean drag polar C_d0, k (eq. 24) and the maximum
climb thrust of the type's default engine.

Thrust model (where it differs from eq. 23). BADA's climb thrust is a polynomial in altitude
only, T = c1 (1 − z/c2 + c3 z²). openap has no such coefficients: its ``Thrust(ac).climb(tas,
alt, roc)`` is Bartel & Young's two-shaft turbofan model, which also falls with speed (~20 %
from 150 to 300 kt at sea level) and is piecewise in altitude (kinks at 10,000 and 30,000 ft).
A 3rd-degree polynomial in (z, v) misses it by up to 8.5 % in the climb envelope, and calling
openap per particle costs ~150 ms per step at 1M particles. So the thrust is tabulated once per
type on a grid of altitude (every 500 ft, 0–45,000 ft) and true airspeed (every 10 kt,
60–600 kt) at a nominal vertical rate of 1,500 ft/min, and read by bilinear interpolation
(``climb_thrust``); outside the grid the nearest edge value is used. openap's thrust rises by
~3 % per 1,000 ft/min of climb rate; that dependence is left out (the table is at 1,500 ft/min),
so the thrust setting η estimated here is relative to openap's climb thrust at 1,500 ft/min.
The filter and the simulator both use this table, so a simulated flight has no model mismatch.

Atmosphere: ISA (ISO 2533) troposphere and lower stratosphere, ``isa_density``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from core.errors import ParameterError
from core.units import FT, G0, KT

# ISA constants (ISO 2533)
RHO0 = 1.225  # kg/m³, sea-level density
T0_ISA = 288.15  # K, sea-level temperature
LAPSE = 0.0065  # K/m, troposphere lapse rate
R_AIR = 287.05287  # J/(kg K), specific gas constant of dry air
H_TROPO = 11000.0  # m, tropopause
T_TROPO = T0_ISA - LAPSE * H_TROPO  # K, 216.65
RHO_TROPO = RHO0 * (T_TROPO / T0_ISA) ** (G0 / (R_AIR * LAPSE) - 1.0)
THRUST_ROC_FPM = 1500.0  # ft/min, nominal climb rate of the thrust table
TABLE_ALT_FT = np.arange(0.0, 45000.0 + 1.0, 500.0)
TABLE_TAS_KT = np.arange(60.0, 600.0 + 1.0, 10.0)


def isa_density(z_m: np.ndarray) -> np.ndarray:
    """ISA air density (kg/m³) at geopotential altitude ``z_m`` (m), troposphere and above.

    Keeps the dtype of ``z_m`` (float32 in the particle filter).
    """
    z = np.asarray(z_m)
    dtype = z.dtype if z.dtype in (np.float32, np.float64) else np.dtype(np.float64)
    z = z.astype(dtype, copy=False)
    exponent = dtype.type(G0 / (R_AIR * LAPSE) - 1.0)
    rho = np.minimum(z, dtype.type(H_TROPO))
    rho *= dtype.type(-LAPSE / T0_ISA)
    rho += dtype.type(1.0)
    np.power(rho, exponent, out=rho)
    rho *= dtype.type(RHO0)
    if z.size and float(z.max()) > H_TROPO:  # lower stratosphere: isothermal
        rho *= np.exp(dtype.type(-G0 / (R_AIR * T_TROPO)) * np.maximum(z - H_TROPO, 0.0))
    return rho


@dataclass(frozen=True, eq=False)
class Performance:
    """What the point-mass model needs to know about one aircraft type (SI units)."""

    typecode: str  # upper-case ICAO designator, e.g. "B737"
    name: str  # e.g. "Boeing 737-700"
    oew_kg: float  # operating empty weight
    mtow_kg: float  # maximum take-off weight
    wing_area_m2: float  # S in eq. 24
    cd0: float  # clean zero-lift drag coefficient, eq. 24
    k: float  # induced drag factor, eq. 24
    engine: str  # openap's default engine
    thrust_table_n: np.ndarray  # (len(TABLE_ALT_FT), len(TABLE_TAS_KT)) max climb thrust (N)

    def climb_thrust(self, z_m: np.ndarray, v_ms: np.ndarray) -> np.ndarray:
        """Maximum climb thrust T (N) at altitude ``z_m`` (m) and true airspeed ``v_ms`` (m/s).

        Bilinear interpolation in the openap table; stands in for eq. 23 (module docstring).
        Keeps the dtype of ``z_m``.
        """
        return _bilinear(self._table32 if np.asarray(z_m).dtype == np.float32
                         else self.thrust_table_n, z_m, v_ms)

    @functools.cached_property
    def _table32(self) -> np.ndarray:
        return self.thrust_table_n.astype(np.float32)


_HINGE_MAX_CELLS = 4  # a cloud over at most this many cells: hinge form, no gathers


def _hinge_matrix(k: int) -> np.ndarray:
    """D with f(x) = Σ_i (D t)_i b_i(x) for nodes t_0..t_k, b = (1, x, (x−1)⁺, …, (x−k+1)⁺).

    The piecewise-linear interpolant through k + 1 nodes at 0..k: t_0, the first slope, then
    each slope change (a second difference) at the interior nodes.
    """
    D = np.zeros((k + 1, k + 1))
    D[0, 0] = 1.0
    if k >= 1:
        D[1, :2] = (-1.0, 1.0)
    for i in range(2, k + 1):
        D[i, i - 2:i + 1] = (1.0, -2.0, 1.0)
    return D


def _bilinear_hinges(table: np.ndarray, fz: np.ndarray, fv: np.ndarray,
                     iz0: int, iz1: int, iv0: int, iv1: int) -> np.ndarray:
    """Bilinear interpolation over the cells [iz0, iz1] × [iv0, iv1] without gathers.

    Bilinear interpolation is the tensor product of two 1-D piecewise-linear interpolants;
    each is written in the hinge basis (1, x, (x−1)⁺, …), so T = Σ_ij C_ij b_i(z) b_j(v) with
    C = D_z T_patch D_vᵀ: a few element-wise products instead of four index gathers.
    ``fz``, ``fv`` are overwritten.
    """
    dtype = table.dtype.type
    kz, kv = iz1 - iz0 + 1, iv1 - iv0 + 1
    patch = np.asarray(table[iz0:iz1 + 2, iv0:iv1 + 2], dtype=np.float64)
    C = _hinge_matrix(kz) @ patch @ _hinge_matrix(kv).T
    fz -= dtype(iz0)
    fv -= dtype(iv0)
    bz = [None, fz] + [np.maximum(fz - dtype(i), dtype(0.0)) for i in range(1, kz)]
    bv = [None, fv] + [np.maximum(fv - dtype(j), dtype(0.0)) for j in range(1, kv)]
    out = np.full(fz.shape, dtype(C[0, 0]), dtype=table.dtype)
    tmp = np.empty_like(out)
    for i, b_i in enumerate(bz):
        row = np.full(fz.shape, dtype(C[i, 0]), dtype=table.dtype) if i else out
        for j in range(1, kv + 1):  # Σ_j C_ij b_j(v)
            np.multiply(bv[j], dtype(C[i, j]), out=tmp)
            row += tmp
        if i:
            row *= b_i
            out += row
    return out


def _bilinear(table: np.ndarray, z_m: np.ndarray, v_ms: np.ndarray) -> np.ndarray:
    """Bilinear interpolation; when every point lies in one cell, with that cell's scalars."""
    dtype = table.dtype.type
    nz, nv = table.shape
    fz = np.asarray(z_m, dtype=dtype) * dtype(1.0 / (500.0 * FT))
    fv = np.asarray(v_ms, dtype=dtype) - dtype(60.0 * KT)
    fv *= dtype(1.0 / (10.0 * KT))
    np.clip(fz, 0.0, nz - 1.000001, out=fz)
    np.clip(fv, 0.0, nv - 1.000001, out=fv)
    iz0, iz1 = int(fz.min()), int(fz.max())
    iv0, iv1 = int(fv.min()), int(fv.max())
    if iz0 == iz1 and iv0 == iv1:  # fast path, same interpolant
        t00, t01 = dtype(table[iz0, iv0]), dtype(table[iz0, iv0 + 1])
        t10, t11 = dtype(table[iz0 + 1, iv0]), dtype(table[iz0 + 1, iv0 + 1])
        fz -= dtype(iz0)
        fv -= dtype(iv0)
        out = fv * (t11 - t10 - t01 + t00)
        out += t10 - t00
        out *= fz
        fv *= t01 - t00
        out += fv
        out += t00
        return out
    if (iz1 - iz0 + 1) * (iv1 - iv0 + 1) <= _HINGE_MAX_CELLS:
        return _bilinear_hinges(table, fz, fv, iz0, iz1, iv0, iv1)
    iz = fz.astype(np.intp)
    iv = fv.astype(np.intp)
    fz -= iz
    fv -= iv
    flat = table.ravel()
    idx = iz * nv
    idx += iv
    t00 = flat.take(idx)
    t01 = flat.take(idx + 1)
    idx += nv
    t10 = flat.take(idx)
    t11 = flat.take(idx + 1)
    t01 -= t00
    t01 *= fv
    t00 += t01  # low edge
    t11 -= t10
    t11 *= fv
    t10 += t11  # high edge
    t10 -= t00
    t10 *= fz
    t00 += t10
    return t00


def known_types() -> list[str]:
    """openap's aircraft types, upper case."""
    from openap import prop

    return sorted(t.upper() for t in prop.available_aircraft())


def performance(typecode: str) -> Performance:
    """Performance of an ICAO type designator in any case (B737 is the 737-700, C550, a320).

    Raises :class:`ParameterError` listing openap's types when the type is unknown.
    """
    code = str(typecode).strip().upper()
    types = known_types()
    if code not in types:
        raise ParameterError(f"unknown aircraft type '{typecode}'; known types: "
                             + ", ".join(usable_types()))
    try:
        return _performance(code)
    except (KeyError, TypeError, ValueError, IndexError) as exc:  # openap lacks a table
        missing = exc.args[0] if isinstance(exc, KeyError) and exc.args else "data"
        raise ParameterError(f"aircraft type {code}: openap has no {missing} for it, so the "
                             f"mass filter cannot model it; usable types: "
                             + ", ".join(usable_types())) from None


@functools.lru_cache(maxsize=1)
def usable_types() -> tuple[str, ...]:
    """The openap types with everything :func:`performance` reads (mass limits, wing, drag)."""
    from openap import prop

    usable = []
    for code in known_types():
        try:
            ac = prop.aircraft(code.lower())
            limits = ac.get("limits", ac)
            [float(v) for v in (limits["OEW"], limits["MTOW"], ac["wing"]["area"],
                                ac["drag"]["cd0"], ac["drag"]["k"])]
        except (KeyError, TypeError, ValueError):
            continue
        usable.append(code)
    return tuple(usable)


@functools.lru_cache(maxsize=64)
def _performance(code: str) -> Performance:
    import openap
    from openap import prop

    ac = prop.aircraft(code.lower())
    limits = ac.get("limits", ac)
    thrust = openap.Thrust(code.lower())
    alt, tas = np.meshgrid(TABLE_ALT_FT, TABLE_TAS_KT, indexing="ij")
    table = np.asarray(thrust.climb(tas=tas.ravel(), alt=alt.ravel(),
                                    roc=np.full(alt.size, THRUST_ROC_FPM)), dtype=np.float64)
    return Performance(
        typecode=code,
        name=str(ac.get("aircraft", code)),
        oew_kg=float(limits["OEW"]),
        mtow_kg=float(limits["MTOW"]),
        wing_area_m2=float(ac["wing"]["area"]),
        cd0=float(ac["drag"]["cd0"]),
        k=float(ac["drag"]["k"]),
        engine=str(ac.get("engine", {}).get("default", "")),
        thrust_table_n=table.reshape(alt.shape),
    )


__all__ = ["Performance", "isa_density", "known_types", "performance", "usable_types"]
