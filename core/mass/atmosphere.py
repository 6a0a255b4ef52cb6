"""The ISA atmosphere of the point-mass model (ISO 2533): density and temperature.

Altitudes are barometric (pressure altitude, ISA). With a known static air temperature T the
density is ρ = p_ISA(z) / (R T) (:func:`air_density`), else ISA. ``isa_density`` is the ISA
special case (dT = 0).
"""

from __future__ import annotations

import numpy as np

from core.units import G0

RHO0 = 1.225  # kg/m³, sea-level density
P0 = 101325.0  # Pa, sea-level pressure
T0_ISA = 288.15  # K, sea-level temperature
LAPSE = 0.0065  # K/m, troposphere lapse rate
R_AIR = 287.05287  # J/(kg K), specific gas constant of dry air
H_TROPO = 11000.0  # m, tropopause
T_TROPO = T0_ISA - LAPSE * H_TROPO  # K, 216.65
RHO_TROPO = RHO0 * (T_TROPO / T0_ISA) ** (G0 / (R_AIR * LAPSE) - 1.0)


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


def isa_temperature(z_m: np.ndarray | float) -> np.ndarray:
    """ISA static temperature (K) at pressure altitude ``z_m`` (m)."""
    return T0_ISA - LAPSE * np.minimum(np.asarray(z_m, dtype=np.float64), H_TROPO)


def air_density(z_m: np.ndarray, dT_k: float = 0.0) -> np.ndarray:
    """Density (kg/m³) at pressure altitude ``z_m`` (m) with the temperature ISA + ``dT_k``.

    ρ = p_ISA(z) / (R (T_ISA(z) + dT)) = ρ_ISA(z) · T_ISA(z) / (T_ISA(z) + dT): the pressure is
    fixed by the barometric altitude, the temperature is the real one. Keeps the dtype.
    """
    rho = isa_density(z_m)
    if dT_k:
        f = rho.dtype.type  # T_ISA in the particles' float type: no float64 round trip
        t_isa = np.minimum(np.asarray(z_m, dtype=rho.dtype), f(H_TROPO))
        t_isa *= f(-LAPSE)
        t_isa += f(T0_ISA)
        denominator = t_isa + f(dT_k)
        t_isa /= denominator
        rho *= t_isa
    return rho



__all__ = ["H_TROPO", "LAPSE", "P0", "RHO0", "RHO_TROPO", "R_AIR", "T0_ISA", "T_TROPO",
           "air_density", "isa_density", "isa_temperature"]
