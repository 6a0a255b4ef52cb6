"""Does a track show its lift-off? The evidence that decides the take-off segment.

The take-off segment (take-off thrust, flaps; :func:`core.mass.segment.takeoff_window`) is only
right for an aircraft seen leaving the runway. Most ADS-B tracks begin in the air (coverage, or
a file cut to an area), and a climb first seen at 2,000 ft and 200 kt flies climb thrust, clean.
So the automatic choice takes the take-off segment only on evidence, the first of:

1. **On the ground**: a report before the climb's start flagged ``onground``, or a ground speed
   under ``ROLL_MAX_KT`` = 80 kt (taxi or the take-off roll, below the rotation speed of any
   type openap models) within ``LOW_BAND_FT`` of the lowest report.
2. **At a runway's level**: an airport of openap's table (``openap/data/nav/airports.csv``,
   13,796 airports with their elevation) within ``AIRPORT_RADIUS_NM`` = 10 NM of the lowest
   report, whose elevation lies within ``AIRPORT_ABOVE_FT`` = 600 ft below the lowest report
   (or ``AIRPORT_BELOW_FT`` = 600 ft above it: barometric altitude against elevation differs by
   about 27 ft per hPa of QNH). If airports are near but none at that level, the track starts
   above them: not a lift-off.
3. **No airport in reach** (positions of no known airport, e.g. a dead-reckoned recording):
   the lowest report below ``NO_AIRPORT_MAX_FT`` = 1,000 ft (barometric) is taken as lift-off
   from a runway near sea level; above it, not.

A track without lift-off gets the climb segment ("longest"). The one-line ``reason`` goes into
the summary and the JSON ("lowest report 2,010 ft above the lowest airport within 10 NM (EHAM,
-11 ft), 200 kt: not a lift-off").
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pandas as pd

from core.mass.performance_cache import openap_folder
from core.mass.segment import up_to_top

ROLL_MAX_KT = 80.0
LOW_BAND_FT = 300.0
AIRPORT_RADIUS_NM = 10.0
AIRPORT_ABOVE_FT = 600.0
AIRPORT_BELOW_FT = 600.0
NO_AIRPORT_MAX_FT = 1000.0
EARTH_RADIUS_NM = 3440.065  # mean Earth radius, 6,371 km


@dataclass(frozen=True)
class LiftOff:
    """Whether the track shows its lift-off, and why, in one line."""

    shown: bool
    reason: str


@functools.cache
def airports() -> pd.DataFrame:
    """openap's airport table: icao, lat, lon (deg), alt (ft, elevation).

    Found through the package's location, without importing openap: its ``__init__`` loads
    every module (scipy.signal among them), most of a second that a run whose mass filter
    stops before the performance model would spend for nothing."""
    return pd.read_csv(openap_folder() / "data" / "nav" / "airports.csv",
                       usecols=["icao", "lat", "lon", "alt"])


def airports_near(lat: float, lon: float, radius_nm: float = AIRPORT_RADIUS_NM) -> pd.DataFrame:
    """Airports within ``radius_nm`` of (lat, lon), nearest first, with their distance ``nm``."""
    table = airports()
    box = table[(table["lat"] - lat).abs() <= radius_nm / 60.0 + 0.01]
    p1, p2 = np.radians(lat), np.radians(box["lat"].to_numpy())
    dl = np.radians(box["lon"].to_numpy() - lon)
    a = np.sin((p2 - p1) / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin(dl / 2) ** 2
    nm = 2.0 * EARTH_RADIUS_NM * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))  # haversine
    near = box.assign(nm=nm)[nm <= radius_nm]
    return near.sort_values("nm", kind="mergesort")


def liftoff_evidence(reports: pd.DataFrame) -> LiftOff:
    """The module's rule on one aircraft's reports (canonical columns, time order); ground
    evidence counts up to the lowest report, where the climb starts. Only the reports up to
    the track's highest are read: a track that goes on to its landing is judged on its start,
    not on the runway it lands on."""
    alt = reports["altitude"].to_numpy(dtype=float)
    if not np.isfinite(alt).any():
        return LiftOff(False, "no altitude: not a lift-off")
    n = up_to_top(alt)
    reports, alt = reports.iloc[:n], alt[:n]
    low = int(np.nanargmin(alt))
    low_ft = float(alt[low])
    t = reports["timestamp"].to_numpy(dtype=float)
    before = t <= t[low]
    band = before & (alt <= low_ft + LOW_BAND_FT)
    if "onground" in reports and (reports["onground"].to_numpy(dtype=float)[before] > 0.5).any():
        return LiftOff(True, "reports on the ground before the climb: lift-off")
    gs = (reports["groundspeed"].to_numpy(dtype=float) if "groundspeed" in reports
          else np.full(len(reports), np.nan))
    slow = band & (gs < ROLL_MAX_KT)
    if slow.any():
        return LiftOff(True, f"ground speed {np.nanmin(gs[slow]):.0f} kt at {low_ft:,.0f} ft "
                             "before the climb: on the runway, lift-off")
    lat = float(reports["latitude"].to_numpy(dtype=float)[low])
    lon = float(reports["longitude"].to_numpy(dtype=float)[low])
    speed = f", {gs[low]:.0f} kt" if np.isfinite(gs[low]) else ""
    near = airports_near(lat, lon) if np.isfinite(lat) and np.isfinite(lon) else airports()[:0]
    if len(near):
        above = low_ft - near["alt"].to_numpy(dtype=float)
        level = (above <= AIRPORT_ABOVE_FT) & (above >= -AIRPORT_BELOW_FT)
        if level.any():
            ap = near[level].iloc[0]
            return LiftOff(True, f"lowest report {_level(low_ft - ap['alt'])} {ap['icao']}'s "
                                 f"elevation ({ap['alt']:,.0f} ft), {ap['nm']:.1f} NM from it"
                                 f"{speed}: lift-off")
        lowest = near.loc[near["alt"].idxmin()]
        return LiftOff(False, f"lowest report {_level(low_ft - lowest['alt'])} the lowest "
                              f"airport within {AIRPORT_RADIUS_NM:.0f} NM ({lowest['icao']}, "
                              f"{lowest['alt']:,.0f} ft){speed}: not a lift-off")
    if low_ft <= NO_AIRPORT_MAX_FT:
        return LiftOff(True, f"no airport within {AIRPORT_RADIUS_NM:.0f} NM; lowest report at "
                             f"{low_ft:,.0f} ft, under {NO_AIRPORT_MAX_FT:,.0f} ft{speed}: "
                             "taken as lift-off")
    return LiftOff(False, f"no airport within {AIRPORT_RADIUS_NM:.0f} NM; lowest report at "
                          f"{low_ft:,.0f} ft, over {NO_AIRPORT_MAX_FT:,.0f} ft{speed}: "
                          "not a lift-off")


def _level(diff_ft: float) -> str:
    return f"{diff_ft:,.0f} ft above" if diff_ft >= 0 else f"{-diff_ft:,.0f} ft below"
