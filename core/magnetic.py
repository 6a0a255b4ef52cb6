"""Magnetic declination from the World Magnetic Model (pygeomag), to turn magnetic heading true.

Mode-S EHS BDS 6,0 gives the MAGNETIC heading; wind needs the TRUE one (paper Fig. 1). The WMM
epoch whose 5-year life span contains the date is used (2010, 2015, 2020, 2025); dates outside
all of them use the nearest epoch. Declination varies slowly (about 0.1° per year, well under a
degree across a terminal area), so one value per aircraft-hour would do; it is computed per
position anyway since it is cheap once per distinct (lat, lon, year) rounded to 0.1°.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray
from pygeomag import GeoMag

_EPOCHS = (2010, 2015, 2020, 2025)


@lru_cache(maxsize=8)
def _model(epoch: int) -> GeoMag:
    name = "WMM_2015v2.COF" if epoch == 2015 else f"WMM_{epoch}.COF"
    return GeoMag(coefficients_file=f"wmm/{name}")


@lru_cache(maxsize=65536)
def _declination(lat: float, lon: float, year: float) -> float:
    epoch = max(e for e in _EPOCHS if e <= max(year, _EPOCHS[0]))
    year = min(max(year, epoch), epoch + 4.99)
    return float(_model(epoch).calculate(glat=lat, glon=lon, alt=0.0, time=year).d)


def declination_deg(lat_deg: ArrayLike, lon_deg: ArrayLike,
                    t_unix: ArrayLike) -> NDArray[np.float64]:
    """Declination (deg, east positive): true heading = magnetic heading + declination."""
    lat = np.round(np.asarray(lat_deg, dtype=float), 1)
    lon = np.round(np.asarray(lon_deg, dtype=float), 1)
    ts = pd.to_datetime(np.asarray(t_unix, dtype=float), unit="s", utc=True)
    year = np.round(np.asarray(ts.year + (ts.day_of_year - 1) / 365.25, dtype=float), 2)
    lat, lon, year = np.broadcast_arrays(lat, lon, year)
    out = np.array([_declination(a, b, c) if np.isfinite(a) and np.isfinite(b) else np.nan
                    for a, b, c in zip(lat.ravel(), lon.ravel(), year.ravel(), strict=True)])
    return out.reshape(lat.shape)
