"""Static air temperature from Mode-S: BDS 4,4 (MRAR), else Mach (BDS 6,0) and TAS.

Used by the decoder (``core.adsb``) for its ``temperature`` and ``temperature_source`` columns;
the mass filter takes the deviation from ISA for density and thrust (``core.mass.temperature``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

T0_K, A0_MS = 288.15, 340.294  # ISA sea-level temperature and speed of sound
TEMPERATURE_TOL_K = 40.0  # |T − T_ISA(altitude)| above this: not a temperature
SAME_SECOND_S = 1.0  # Mach and TAS at most this far apart give a temperature


def bds44_temperature(hexstr: str) -> float:
    """A Comm-B frame no standard register fits: BDS 4,4 static air temperature, °C (NaN: not 4,4).

    pyModeS tries 4,4 only on request (its test is heuristic); the decoder tries it only on
    frames that nothing else claimed, so the 5,0 / 6,0 readings stay as they are.
    """
    from pyModeS.decoder.bds import bds44

    payload = int(hexstr[8:22], 16)
    if not bds44.is_bds44(payload):
        return np.nan
    value = bds44.decode_bds44(payload).get("static_air_temperature")
    return np.nan if value is None else float(value)


def add_temperature(table: pd.DataFrame, mach: pd.Series, tas: pd.Series) -> None:
    """Static air temperature (°C) per second and its source, in place.

    ``table`` holds ``sat44`` (BDS 4,4, removed here), ``mach`` (removed) and ``altitude``;
    ``mach``, ``tas``: the reports of the same second. BDS 4,4 where present; else
    T = T0 (TAS / (M a0))²; a value more than ``TEMPERATURE_TOL_K`` from ISA at the row's
    altitude is left out (a misread register). Neither: NaN (the mass filter then takes ISA).
    """
    sat44 = table.pop("sat44").to_numpy(dtype=float)
    table.pop("mach")
    m, v = mach.to_numpy(dtype=float), tas.to_numpy(dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        from_mach = T0_K * (v * 0.514444 / (m * A0_MS)) ** 2 - 273.15
    alt_m = np.minimum(table["altitude"].to_numpy(dtype=float) * 0.3048, 11000.0)
    isa_c = T0_K - 0.0065 * alt_m - 273.15
    ok44 = np.abs(sat44 - isa_c) <= TEMPERATURE_TOL_K
    okm = (m > 0.1) & (np.abs(from_mach - isa_c) <= TEMPERATURE_TOL_K) & ~ok44
    table["temperature"] = np.where(ok44, sat44, np.where(okm, from_mach, np.nan))
    source = np.full(len(table), None, dtype=object)
    source[ok44], source[okm] = "BDS 4,4", "Mach and TAS"
    table["temperature_source"] = pd.Series(source, index=table.index, dtype="string")
