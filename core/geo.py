"""Geodetic lat/lon/alt to a local east/north/up (ENU) frame around a reference point.

WGS-84 ellipsoid, exact ECEF rotation (not a flat-earth approximation), so tracks 100 km away
from the reference keep metre-level geometry.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

_A = 6378137.0  # m, WGS-84 semi-major axis
_F = 1.0 / 298.257223563  # WGS-84 flattening
_E2 = _F * (2.0 - _F)


def _ecef(lat_deg: ArrayLike, lon_deg: ArrayLike, h_m: ArrayLike) -> NDArray[np.float64]:
    lat = np.radians(np.asarray(lat_deg, dtype=float))
    lon = np.radians(np.asarray(lon_deg, dtype=float))
    h = np.asarray(h_m, dtype=float)
    n = _A / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
    return np.stack([
        (n + h) * np.cos(lat) * np.cos(lon),
        (n + h) * np.cos(lat) * np.sin(lon),
        (n * (1.0 - _E2) + h) * np.sin(lat),
    ])


def to_enu(lat_deg: ArrayLike, lon_deg: ArrayLike, h_m: ArrayLike,
           ref_lat_deg: float, ref_lon_deg: float) -> NDArray[np.float64]:
    """East, north, up (m) of points relative to (ref_lat, ref_lon, 0 m).

    Returns an array of shape (3, n). ``h_m`` is height in metres (barometric altitude is used as
    a stand-in for geometric height, as is usual for terminal-area work).
    """
    p = _ecef(lat_deg, lon_deg, h_m)
    p0 = _ecef(ref_lat_deg, ref_lon_deg, 0.0)
    d = p - p0.reshape(3, *([1] * (p.ndim - 1)))
    lat0, lon0 = np.radians(ref_lat_deg), np.radians(ref_lon_deg)
    sl, cl, so, co = np.sin(lat0), np.cos(lat0), np.sin(lon0), np.cos(lon0)
    east = -so * d[0] + co * d[1]
    north = -sl * co * d[0] - sl * so * d[1] + cl * d[2]
    up = cl * co * d[0] + cl * so * d[1] + sl * d[2]
    return np.stack([east, north, up])


def from_enu(east_m: ArrayLike, north_m: ArrayLike, up_m: ArrayLike,
             ref_lat_deg: float, ref_lon_deg: float) -> NDArray[np.float64]:
    """Inverse of :func:`to_enu`: (lat_deg, lon_deg, h_m), shape (3, n). Iterative (Bowring)."""
    e, n, u = (np.asarray(v, dtype=float) for v in (east_m, north_m, up_m))
    lat0, lon0 = np.radians(ref_lat_deg), np.radians(ref_lon_deg)
    sl, cl, so, co = np.sin(lat0), np.cos(lat0), np.sin(lon0), np.cos(lon0)
    p0 = _ecef(ref_lat_deg, ref_lon_deg, 0.0)
    x = p0[0] - so * e - sl * co * n + cl * co * u
    y = p0[1] + co * e - sl * so * n + cl * so * u
    z = p0[2] + cl * n + sl * u
    lon = np.arctan2(y, x)
    r = np.hypot(x, y)
    lat = np.arctan2(z, r * (1.0 - _E2))
    for _ in range(5):
        nn = _A / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
        h = r / np.cos(lat) - nn
        lat = np.arctan2(z, r * (1.0 - _E2 * nn / (nn + h)))
    nn = _A / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
    h = r / np.cos(lat) - nn
    return np.stack([np.degrees(lat), np.degrees(lon), h])
