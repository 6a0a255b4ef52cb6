"""Where a Mode-S aircraft is: surface frames placed, and positions on the 1 Hz grid.

Part of :func:`core.adsb.decode_frames` (its module docstring states the rules): surface CPR
frames are decoded locally against the same aircraft's nearest airborne position (within
``SURFACE_REF_S``), and latitude, longitude and altitude are interpolated to whole seconds
between reports at most ``max_gap_s`` apart (:mod:`core.timegrid`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from core.timegrid import interpolate_gapped, seconds_grid
from core.vectors import wrap_deg

SURFACE_REF_S = 1800.0  # s, airborne position used to resolve a surface frame


def surface_positions(reports: pd.DataFrame) -> None:
    """Decode surface CPR frames locally against the aircraft's nearest airborne position."""
    surface = reports["cpr_format"].to_numpy() >= 0
    if not surface.any():
        return
    from pyModeS.position import surface_position_with_ref

    airborne = reports[reports["latitude"].notna()][["timestamp", "icao24", "latitude",
                                                     "longitude"]]
    left = reports.loc[surface, ["timestamp", "icao24"]].reset_index(names="row")
    ref = pd.merge_asof(left, airborne, on="timestamp", by="icao24", direction="nearest",
                        tolerance=SURFACE_REF_S)
    ref = ref[ref["latitude"].notna()]
    lat = reports["latitude"].to_numpy().copy()
    lon = reports["longitude"].to_numpy().copy()
    fmt, clat, clon = (reports[c].to_numpy() for c in ("cpr_format", "cpr_lat", "cpr_lon"))
    for i, la, lo in zip(ref["row"], ref["latitude"], ref["longitude"], strict=True):
        lat[i], lon[i] = surface_position_with_ref(int(fmt[i]), int(clat[i]), int(clon[i]),
                                                   la, lo)
    reports["latitude"], reports["longitude"] = lat, lon


def aircraft_grid(rep: pd.DataFrame, max_gap_s: float) -> pd.DataFrame | None:
    """Seconds of one aircraft with interpolated latitude, longitude and altitude."""
    pos = rep[rep["latitude"].notna()]
    alt = rep[rep["altitude"].notna()]
    if len(pos) < 2 or len(alt) < 1:
        return None
    pt = pos["timestamp"].to_numpy()
    grid = seconds_grid(pt, max_empty_s=max_gap_s)  # seconds farther from reports stay empty
    if grid.size == 0:
        return None
    lon_unwrapped = np.degrees(np.unwrap(np.radians(pos["longitude"].to_numpy())))
    lat = interpolate_gapped(pt, pos["latitude"].to_numpy(), grid, max_gap_s)
    lon = interpolate_gapped(pt, lon_unwrapped, grid, max_gap_s)
    altitude = interpolate_gapped(alt["timestamp"].to_numpy(), alt["altitude"].to_numpy(),
                                  grid, max_gap_s)
    keep = np.isfinite(lat) & np.isfinite(lon) & np.isfinite(altitude)
    if not keep.any():
        return None
    lon = wrap_deg(lon[keep])
    return pd.DataFrame({"timestamp": grid[keep], "icao24": rep["icao24"].iloc[0],
                         "latitude": lat[keep], "longitude": lon, "altitude": altitude[keep]})
