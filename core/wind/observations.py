"""Wind observations from flight reports, with the quality control of in 't Veld et al. section III.

A report gives a wind either directly (``wind_speed``/``wind_direction`` columns, AMDAR style) or as
ground vector − air vector (paper Fig. 1): groundspeed/track from ADS-B minus true airspeed/TRUE
heading from Mode-S EHS. The paper names "system cross checks, gross error limits and outlier
rejection" without numbers; the choices here are:

* cross check: a derived wind needs TAS >= 80 kt and groundspeed >= 50 kt (airborne; on the ground
  heading and TAS are not meaningful), and a ground-air speed difference that is not itself a gross
  error (below).
* gross error limit: wind speed above 100 m/s (about 195 kt, beyond any jet stream in a terminal
  area) is rejected. The shared Schiphol data has spikes of hundreds of m/s.
* outlier rejection: per aircraft, a report whose wind vector is more than 10 m/s away from the
  median vector of that aircraft's 11 surrounding reports (centred, at least 3) is rejected.

Every rejected report is counted by reason in :attr:`WindObservations.rejected`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from core.errors import count_dropped
from core.flight import Flight
from core.units import KT
from core.vectors import components, speed_direction_from_uv, uv_from_speed_direction

GROSS_SPEED_MS = 100.0
MIN_TAS_KT = 80.0
MIN_GS_KT = 50.0
OUTLIER_MS = 10.0
OUTLIER_WINDOW = 11


@dataclass(frozen=True)
class WindObservations:
    """Wind reports in time order. Directions are meteorological: where the wind comes FROM."""

    t: NDArray[np.float64]  # unix s
    icao24: NDArray[np.object_]
    alt_ft: NDArray[np.float64]
    east_m: NDArray[np.float64]
    north_m: NDArray[np.float64]
    speed_ms: NDArray[np.float64]
    direction_deg: NDArray[np.float64]  # FROM, [0, 360)
    u_ms: NDArray[np.float64]  # east component of the air motion (toward east > 0)
    v_ms: NDArray[np.float64]  # north component
    derived: NDArray[np.bool_]  # True: ground - air vector; False: reported
    rejected: dict[str, int] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    def subset(self, keep: NDArray[np.bool_]) -> WindObservations:
        """The observations where ``keep`` is true (same rejection counts); these same
        (frozen) observations when all are kept, without a copy."""
        if keep.all():
            return self
        return WindObservations(
            **{name: getattr(self, name)[keep] for name in _ARRAYS}, rejected=dict(self.rejected))


_ARRAYS = ("t", "icao24", "alt_ft", "east_m", "north_m", "speed_ms", "direction_deg", "u_ms",
           "v_ms", "derived")


def wind_observations(flight: Flight) -> WindObservations:
    """All usable wind observations of a flight file, quality-controlled (see module docstring)."""
    f = flight.frame
    rejected: dict[str, int] = {}
    reported = f["wind_speed"].notna() & f["wind_direction"].notna()
    air = (f["groundspeed"].notna() & f["track"].notna() & f["tas"].notna()
           & f["heading"].notna() & ~reported)
    slow = air & ((f["tas"] < MIN_TAS_KT) | (f["groundspeed"] < MIN_GS_KT))
    count_dropped(rejected, "too slow for an air-vector wind (on the ground?)", int(slow.sum()))
    air &= ~slow

    u = np.full(len(f), np.nan)
    v = np.full(len(f), np.nan)
    ru, rv = uv_from_speed_direction(f["wind_speed"].to_numpy() * KT,
                                     f["wind_direction"].to_numpy())
    u[reported], v[reported] = ru[reported], rv[reported]
    ge, gn = components(f["groundspeed"].to_numpy() * KT, f["track"].to_numpy())
    ae, an = components(f["tas"].to_numpy() * KT, f["heading"].to_numpy())
    du, dv = ge - ae, gn - an  # paper Fig. 1: wind = ground vector - air vector
    u[air], v[air] = du[air], dv[air]

    has = reported | air
    speed = np.hypot(u, v)
    gross = has & (speed > GROSS_SPEED_MS)
    count_dropped(rejected, f"gross error (wind > {GROSS_SPEED_MS:g} m/s)", int(gross.sum()))
    has &= ~gross
    sel = np.flatnonzero(has.to_numpy())
    outlier = _outliers(f["icao24"].to_numpy()[sel], u[sel], v[sel])
    count_dropped(rejected, f"outlier (> {OUTLIER_MS:g} m/s from its aircraft's running median)",
         int(outlier.sum()))
    sel = sel[~outlier]

    spd, dirn = speed_direction_from_uv(u[sel], v[sel])
    return WindObservations(
        t=f["timestamp"].to_numpy(dtype=float)[sel],
        icao24=f["icao24"].to_numpy(dtype=object)[sel],
        alt_ft=f["altitude"].to_numpy(dtype=float)[sel],
        east_m=f["east_m"].to_numpy(dtype=float)[sel],
        north_m=f["north_m"].to_numpy(dtype=float)[sel],
        speed_ms=spd, direction_deg=dirn, u_ms=u[sel], v_ms=v[sel],
        derived=air.to_numpy()[sel], rejected=rejected,
    )


def _outliers(icao: NDArray[np.object_], u: NDArray[np.float64], v: NDArray[np.float64]
              ) -> NDArray[np.bool_]:
    """Reports far from the running median vector of their own aircraft."""
    if len(u) == 0:
        return np.zeros(0, dtype=bool)
    frame = pd.DataFrame({"icao": icao, "u": u, "v": v})
    grouped = frame.groupby("icao", sort=False)[["u", "v"]]
    med = grouped.rolling(OUTLIER_WINDOW, center=True, min_periods=3).median()
    med = med.reset_index(level=0, drop=True).reindex(frame.index)
    dev = np.hypot(frame["u"] - med["u"], frame["v"] - med["v"]).to_numpy()
    return np.nan_to_num(dev, nan=0.0) > OUTLIER_MS
