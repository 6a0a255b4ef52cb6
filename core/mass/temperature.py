"""Temperature deviation from ISA per second of a climb, for the mass filter's density and thrust.

The ``temperature`` column (static air temperature, °C) comes from a project CSV or from the
decoder (BDS 4,4 meteorological reports, or Mach and TAS: ``core.temperature``); where it is
unknown the filter flies the ISA (ΔT = 0) and says so in the segment's ``temperature_source``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from core.mass.performance import isa_temperature
from core.timegrid import interpolate_reports

MAX_GAP_S = 3.0  # s, as the segment's other columns (core.mass.segment)
TEMPERATURE_SOURCES = ("ISA", "temperature column", "BDS 4,4", "Mach and TAS")
TEMPERATURE_SMOOTH_S = 31  # s, running median of the per-second temperature deviation


def temperature_deviation(rep: pd.DataFrame, t: np.ndarray, grid: np.ndarray,
                          z_m: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """Per second: temperature deviation from ISA (K; 0 where unknown) and its source code.

    From the ``temperature`` column (°C, static air temperature) at the barometric altitude,
    smoothed by a running median over ``TEMPERATURE_SMOOTH_S`` (a temperature from Mach and
    TAS is quantised to ~3 K per report). The code indexes ``TEMPERATURE_SOURCES``: a decoded
    file names its source per row (``temperature_source``), a project CSV is "temperature
    column".
    """
    code = np.zeros(len(grid), dtype=np.int8)
    if "temperature" not in rep or not np.isfinite(rep["temperature"].to_numpy(float)).any():
        return np.zeros(len(grid)), code
    temp_c = interpolate_reports(t, rep["temperature"].to_numpy(dtype=float), grid,
                                 MAX_GAP_S)
    dT = temp_c + 273.15 - isa_temperature(z_m.to_numpy(dtype=float))
    dT = pd.Series(dT).rolling(TEMPERATURE_SMOOTH_S, center=True, min_periods=1).median()
    dT = dT.to_numpy()
    known = np.isfinite(dT)
    code[known] = 1
    if "temperature_source" in rep:
        named = rep["temperature_source"].astype("string")
        for c, name in enumerate(TEMPERATURE_SOURCES[2:], start=2):
            times = t[(named == name).fillna(False).to_numpy(bool)]
            if times.size:
                near = np.searchsorted(times, grid)
                lo = np.abs(grid - times[np.clip(near - 1, 0, times.size - 1)])
                hi = np.abs(times[np.clip(near, 0, times.size - 1)] - grid)
                code[known & (np.minimum(lo, hi) <= MAX_GAP_S)] = c
    return np.where(known, dT, 0.0), code


def temperature_source(codes: np.ndarray) -> str:
    """The temperature sources of some seconds, the most used first: "BDS 4,4 + ISA"."""
    counts = np.bincount(np.asarray(codes, dtype=np.int64), minlength=len(TEMPERATURE_SOURCES))
    used = [TEMPERATURE_SOURCES[c] for c in np.argsort(-counts, kind="stable") if counts[c]]
    return " + ".join(used) or "ISA"
