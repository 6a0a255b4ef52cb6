"""Aircraft performance for the point-mass model of Sun et al. (eq. 21–25), from openap 2.6.

The paper takes its performance from BADA 3 (licensed); this module takes the open openap data:
OEW and MTOW (kg), wing area S (m²), the drag polar C_d0, k (eq. 24, clean or with flaps and
gear) and the maximum thrust of the type's default engine.

Thrust model (where it differs from eq. 23). BADA's climb thrust is a polynomial in altitude
only, T = c1 (1 − z/c2 + c3 z²). openap has no such coefficients: its ``Thrust(ac).climb(tas,
alt, roc, dT)`` is Bartel & Young's two-shaft turbofan model, which falls with speed (~20 %
from 150 to 300 kt at sea level), rises with the climb rate (~4 % from 1,500 to 3,000 ft/min),
falls with temperature (~2.5 % at ISA+15) and is piecewise in altitude (a kink at 10,000 ft and
a 4 % jump at 30,000 ft). Calling openap for every particle costs ~150 ms a step at 1M
particles, so the thrust is tabulated once per type on a regular grid

    altitude  0–45,000 ft every 500 ft  (the 30,000 ft node twice: below and above the jump)
    TAS       60–600 kt every 10 kt
    |roc|     0–6,000 ft/min every 500 ft/min   (openap uses the absolute climb rate)
    dT        −25…+15 K every 5 K               (openap clips dT to this range)

and read by multilinear interpolation (:func:`interpolate_table`, pure numpy, no openap call).
Off-grid it stays within 1 % of openap over the climb envelope (``tests/core/test_mass_model``
checks random points); outside the grid the nearest edge value is used. The take-off thrust
(``Thrust(ac).takeoff(tas, alt, dT)``, no climb-rate term) has its own table on the same grid
(its roc axis is flat), used for the segment right after lift-off.

The table is read at the particle's own altitude, airspeed and vertical rate, and at the
temperature deviation of the observation (the same for every particle at a step).

The atmosphere (ISA, or ISA + dT) is ``core.mass.atmosphere``'s, re-exported here. Each type's
record is kept on disk (``core.mass.performance_cache``), so a later run reads it back instead
of importing openap.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from core.errors import ParameterError
from core.mass.atmosphere import air_density, isa_density, isa_temperature
from core.mass.performance_cache import (
    key,
    load_polar,
    load_record,
    openap_folder,
    save_polar,
    save_record,
)
from core.units import FPM, FT, KT

# Thrust grid (see the module docstring)
ALT_STEP_FT, ALT_MAX_FT = 500.0, 45000.0
ALT_BREAK_FT = 30000.0  # openap's thrust jumps here: the node is stored twice
TAS_MIN_KT, TAS_STEP_KT, TAS_MAX_KT = 60.0, 10.0, 600.0
ROC_STEP_FPM, ROC_MAX_FPM = 500.0, 6000.0
DT_MIN_K, DT_STEP_K, DT_MAX_K = -25.0, 5.0, 15.0
TABLE_ALT_FT = np.arange(0.0, ALT_MAX_FT + 1.0, ALT_STEP_FT)
TABLE_TAS_KT = np.arange(TAS_MIN_KT, TAS_MAX_KT + 1.0, TAS_STEP_KT)
TABLE_ROC_FPM = np.arange(0.0, ROC_MAX_FPM + 1.0, ROC_STEP_FPM)
TABLE_DT_K = np.arange(DT_MIN_K, DT_MAX_K + 0.1, DT_STEP_K)
_BREAK_INDEX = round(ALT_BREAK_FT / ALT_STEP_FT)  # 60
THRUST_ROC_FPM = 1500.0  # ft/min, climb rate assumed where a caller gives none


@dataclass(frozen=True, eq=False)
class ThrustTable:
    """Thrust (N) on the regular grid of the module docstring, axes (alt, tas, |roc|, dT).

    ``values[i, j, k, l]``: altitude node i (the 30,000 ft node twice, at ``_BREAK_INDEX`` for
    the segment below and ``_BREAK_INDEX + 1`` above), TAS node j, climb-rate node k, dT node
    l. :meth:`at` reads it; :meth:`slice_dT` gives the 3-D table at one temperature deviation
    for a kernel that reads (alt, tas, roc) itself.
    """

    values: np.ndarray  # float64 (len(TABLE_ALT_FT) + 1, len(TABLE_TAS_KT), len(ROC), len(DT))

    def slice_dT(self, dT_k: float, dtype: np.dtype[Any] | type = np.float64) -> np.ndarray:
        """The (alt, tas, roc) table at ``dT_k`` (K, linear between dT nodes, clipped)."""
        return _slice_dT(self, float(dT_k), np.dtype(dtype).str)

    def at(self, z_m: np.ndarray, v_ms: np.ndarray, vz_ms: np.ndarray | float,
           dT_k: float = 0.0) -> np.ndarray:
        """Thrust (N) at altitude ``z_m`` (m), TAS ``v_ms`` (m/s), vertical rate ``vz_ms``
        (m/s) and temperature deviation ``dT_k`` (K, one value for all points).

        Keeps the dtype of ``z_m`` (float32 or float64).
        """
        z = np.asarray(z_m)
        dtype = z.dtype if z.dtype in (np.float32, np.float64) else np.dtype(np.float64)
        return interpolate_table(self.slice_dT(dT_k, dtype), z.astype(dtype, copy=False),
                                 np.asarray(v_ms, dtype=dtype),
                                 np.broadcast_to(np.asarray(vz_ms, dtype=dtype), z.shape))


@functools.lru_cache(maxsize=512)
def _slice_dT(table: ThrustTable, dT_k: float, dtype: str) -> np.ndarray:
    f = (min(max(dT_k, DT_MIN_K), DT_MAX_K) - DT_MIN_K) / DT_STEP_K
    i = min(int(f), len(TABLE_DT_K) - 2)
    f -= i
    v = table.values
    return np.ascontiguousarray((1.0 - f) * v[..., i] + f * v[..., i + 1]).astype(dtype)


def grid_coordinates(z_m: np.ndarray, v_ms: np.ndarray, vz_ms: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fractional indices (alt, tas, roc) into a 3-D thrust table, clipped to the grid.

    Altitude above the 30,000 ft break is shifted by one node (the break is stored twice).
    Keeps the dtype of ``z_m``; new arrays.
    """
    dtype = z_m.dtype.type
    n_alt, n_tas, n_roc = len(TABLE_ALT_FT) + 1, len(TABLE_TAS_KT), len(TABLE_ROC_FPM)
    fz = z_m * dtype(1.0 / (ALT_STEP_FT * FT))
    fz += (fz > dtype(_BREAK_INDEX)).astype(dtype)
    fv = v_ms - dtype(TAS_MIN_KT * KT)
    fv *= dtype(1.0 / (TAS_STEP_KT * KT))
    fr = np.abs(vz_ms) * dtype(1.0 / (ROC_STEP_FPM * FPM))
    np.clip(fz, 0.0, n_alt - 1.0001, out=fz)
    np.clip(fv, 0.0, n_tas - 1.0001, out=fv)
    np.clip(fr, 0.0, n_roc - 1.0001, out=fr)
    return fz, fv, fr


def interpolate_table(table3: np.ndarray, z_m: np.ndarray, v_ms: np.ndarray,
                      vz_ms: np.ndarray) -> np.ndarray:
    """Trilinear interpolation of a 3-D (alt, tas, roc) thrust table at SI points.

    ``table3`` from :meth:`ThrustTable.slice_dT` (its dtype is the result's); ``z_m``,
    ``v_ms``, ``vz_ms`` arrays of one shape and the same dtype. Pure numpy, no openap call:
    the reference a compiled kernel is tested against. When every point lies in one grid cell
    it uses that cell's eight scalars, else eight gathers.
    """
    dtype = table3.dtype.type
    fz, fv, fr = grid_coordinates(z_m, v_ms, vz_ms)
    iz0, iv0, ir0 = int(fz.min()), int(fv.min()), int(fr.min())
    one_cell = iz0 == int(fz.max()) and iv0 == int(fv.max()) and ir0 == int(fr.max())
    if one_cell:
        c = table3[iz0:iz0 + 2, iv0:iv0 + 2, ir0:ir0 + 2]
        fz -= dtype(iz0)
        fv -= dtype(iv0)
        fr -= dtype(ir0)

        def corner(a: int, b: int) -> np.ndarray:  # linear in roc at one (alt, tas) corner
            out = fr * dtype(c[a, b, 1] - c[a, b, 0])
            out += dtype(c[a, b, 0])
            return out

        low, low1 = corner(0, 0), corner(0, 1)
        low1 -= low
        low1 *= fv
        low += low1
        high, high1 = corner(1, 0), corner(1, 1)
        high1 -= high
        high1 *= fv
        high += high1
        high -= low
        high *= fz
        high += low
        return high
    n_tas, n_roc = table3.shape[1], table3.shape[2]
    iz, iv, ir = fz.astype(np.intp), fv.astype(np.intp), fr.astype(np.intp)
    fz -= iz
    fv -= iv
    fr -= ir
    flat = table3.ravel()
    base = iz * (n_tas * n_roc)
    base += iv * n_roc
    base += ir

    def edge(offset: int) -> np.ndarray:  # linear in roc at one (alt, tas) corner
        lo = flat.take(base + offset)
        hi = flat.take(base + (offset + 1))
        hi -= lo
        hi *= fr
        hi += lo
        return hi

    s_tas, s_alt = n_roc, n_tas * n_roc
    c00, c01 = edge(0), edge(s_tas)
    c10, c11 = edge(s_alt), edge(s_alt + s_tas)
    c01 -= c00
    c01 *= fv
    c00 += c01  # low altitude edge
    c11 -= c10
    c11 *= fv
    c10 += c11  # high altitude edge
    c10 -= c00
    c10 *= fz
    c00 += c10
    return c00


@dataclass(frozen=True)
class DragPolar:
    """C_d0 and k of eq. 24 in one configuration (openap's clean or ``nonclean`` polar)."""

    cd0: float
    k: float
    flap_deg: float = 0.0
    gear_down: bool = False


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
    climb_table: ThrustTable  # openap Thrust.climb(tas, alt, roc, dT)
    takeoff_table: ThrustTable  # openap Thrust.takeoff(tas, alt, dT), flat in roc

    def climb_thrust(self, z_m: np.ndarray, v_ms: np.ndarray,
                     vz_ms: np.ndarray | float | None = None, dT_k: float = 0.0,
                     takeoff: bool = False) -> np.ndarray:
        """Maximum thrust T (N) at altitude ``z_m`` (m), TAS ``v_ms`` (m/s), vertical rate
        ``vz_ms`` (m/s; None: 1,500 ft/min) and temperature deviation ``dT_k`` (K).

        The climb table, or the take-off table with ``takeoff``; stands in for eq. 23
        (module docstring). Keeps the dtype of ``z_m``.
        """
        vz = THRUST_ROC_FPM * FPM if vz_ms is None else vz_ms
        table = self.takeoff_table if takeoff else self.climb_table
        return table.at(z_m, v_ms, vz, dT_k)

    def polar(self, flap_deg: float = 0.0, gear_down: bool = False) -> DragPolar:
        """Drag polar (C_d0, k) with flaps at ``flap_deg`` and the gear up or down."""
        return _polar(self.typecode, round(float(flap_deg), 3), bool(gear_down))


@functools.cache
def _cache_key() -> str:
    return key((TABLE_ALT_FT, TABLE_TAS_KT, TABLE_ROC_FPM, TABLE_DT_K,
                      np.array([ALT_BREAK_FT, ALT_BREAK_FT + 1e-6])))


@functools.lru_cache(maxsize=256)
def _polar(code: str, flap_deg: float, gear_down: bool) -> DragPolar:
    """The clean polar of the type's record, or a flap and gear polar: stored, else openap's."""
    if flap_deg == 0.0 and not gear_down:
        perf = _performance(code)
        return DragPolar(perf.cd0, perf.k)
    stored = load_polar(code, _cache_key(), flap_deg, gear_down)
    if stored is None:
        stored = _openap_polar(code, flap_deg, gear_down)
        save_polar(code, _cache_key(), flap_deg, gear_down, *stored)
    return DragPolar(stored[0], stored[1], flap_deg, gear_down)


def _openap_polar(code: str, flap_deg: float, gear_down: bool) -> tuple[float, float]:
    """openap's ``Drag.nonclean`` polar (C_d0, k), read back from two openap calls at one q S.

    D = q S (C_d0 + k C_L²) is linear in C_L²: two masses at the same speed and altitude give
    C_d0 and k exactly, whatever openap's formulas for the flap and gear increments.
    """
    import openap

    drag = openap.Drag(code.lower())
    tas_kt, alt_ft = 150.0, 0.0
    masses = np.array([20000.0, 60000.0])
    d = np.asarray(drag.nonclean(mass=masses, tas=np.full(2, tas_kt), alt=np.full(2, alt_ft),
                                 flap_angle=np.full(2, flap_deg), vs=np.zeros(2),
                                 landing_gear=gear_down), dtype=float)
    qs_openap = 0.5 * float(openap.aero.density(0.0)) * (tas_kt * KT) ** 2 \
        * float(drag.aircraft["wing"]["area"])
    cl2 = (masses * openap.aero.g0 / qs_openap) ** 2
    cd = d / qs_openap
    k = (cd[1] - cd[0]) / (cl2[1] - cl2[0])
    return float(cd[0] - k * cl2[0]), float(k)


@functools.cache
def _known_types() -> tuple[str, ...]:
    files = sorted(str(f) for f in (openap_folder() / "data" / "aircraft").glob("*.yml"))
    return tuple(sorted(f[-8:-4].upper() for f in files))


def known_types() -> list[str]:
    """openap's aircraft types, upper case: its aircraft files, listed as
    ``openap.prop.available_aircraft`` does, without importing openap."""
    return list(_known_types())


def check_aircraft_type(typecode: str) -> str:
    """``typecode`` upper case when openap knows it; else :class:`ParameterError` listing the
    types it knows (a check that needs no openap import, so a command can make it first)."""
    code = str(typecode).strip().upper()
    if code not in known_types():
        raise ParameterError(f"unknown aircraft type '{typecode}'; known types: "
                             + ", ".join(usable_types()))
    return code


def performance(typecode: str) -> Performance:
    """Performance of an ICAO type designator in any case (B737 is the 737-700, C550, a320).

    Raises :class:`ParameterError` listing openap's types when the type is unknown.
    """
    code = check_aircraft_type(typecode)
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


def table_altitudes_ft() -> np.ndarray:
    """Altitude of each row of a thrust table (ft): the grid with the break node twice."""
    return np.insert(TABLE_ALT_FT, _BREAK_INDEX + 1, ALT_BREAK_FT)


def build_thrust_tables(code: str) -> tuple[ThrustTable, ThrustTable]:
    """openap's climb and take-off thrust of a type on the grid (~0.2 s): (climb, take-off)."""
    import openap

    thrust = openap.Thrust(code.lower())
    alt_rows = table_altitudes_ft()
    # the row just above the break: openap switches at alt > 30,000 ft
    alt_eval = alt_rows.copy()
    alt_eval[_BREAK_INDEX + 1] = ALT_BREAK_FT + 1e-6
    alt, tas, roc, dT = np.meshgrid(alt_eval, TABLE_TAS_KT, TABLE_ROC_FPM, TABLE_DT_K,
                                    indexing="ij")
    climb = np.asarray(thrust.climb(tas=tas.ravel(), alt=alt.ravel(), roc=roc.ravel(),
                                    dT=dT.ravel()), dtype=np.float64).reshape(alt.shape)
    a2, t2, d2 = np.meshgrid(alt_eval, TABLE_TAS_KT, TABLE_DT_K, indexing="ij")
    to = np.asarray(thrust.takeoff(tas=t2.ravel(), alt=a2.ravel(), dT=d2.ravel()),
                    dtype=np.float64).reshape(a2.shape)
    to = np.repeat(to[:, :, None, :], len(TABLE_ROC_FPM), axis=2)
    return ThrustTable(climb), ThrustTable(np.ascontiguousarray(to))


def _openap_record(code: str) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """A type's record from openap: its thrust tables, and its limits, wing and clean polar."""
    from openap import prop

    ac = prop.aircraft(code.lower())
    limits = ac.get("limits", ac)
    climb, takeoff = build_thrust_tables(code)
    fields = {"name": str(ac.get("aircraft", code)), "oew_kg": float(limits["OEW"]),
              "mtow_kg": float(limits["MTOW"]), "wing_area_m2": float(ac["wing"]["area"]),
              "cd0": float(ac["drag"]["cd0"]), "k": float(ac["drag"]["k"]),
              "engine": str(ac.get("engine", {}).get("default", ""))}
    # the take-off table is flat in roc: one roc column is stored
    return {"climb": climb.values, "takeoff": takeoff.values[:, :, :1, :]}, fields


def _from_record(code: str, arrays: dict[str, np.ndarray], fields: dict[str, object]
                 ) -> Performance:
    takeoff = np.repeat(arrays["takeoff"], len(TABLE_ROC_FPM), axis=2)
    return Performance(typecode=code, climb_table=ThrustTable(arrays["climb"]),
                       takeoff_table=ThrustTable(takeoff), **fields)  # type: ignore[arg-type]


@functools.lru_cache(maxsize=64)
def _performance(code: str) -> Performance:
    """The type's stored record (``core.mass.performance_cache``), else openap's, stored."""
    stored = load_record(code, _cache_key())
    if stored is not None:
        try:
            return _from_record(code, *stored)
        except (KeyError, TypeError, ValueError):  # a record of another layout: build it again
            pass
    arrays, fields = _openap_record(code)
    save_record(code, _cache_key(), arrays, fields)
    return _from_record(code, arrays, fields)


__all__ = ["DragPolar", "Performance", "ThrustTable", "air_density", "grid_coordinates",
           "interpolate_table", "isa_density", "isa_temperature", "known_types",
           "performance", "usable_types"]
