"""The own track of in 't Veld et al.: where the profile is wanted, and d of eq. (10).

Two modes, as in the paper:

* airborne: the track of one aircraft of the file (its nominal path; the whole recorded ground
  track is taken as the planned route, III.A first bullet);
* ground: a fixed station (the paper's up-link case), a single point.

With neither given, a ground station at the reference point the file implies
(:func:`core.flight.implied_origin`: the median position of the reports below 1,000 ft, or
3,000 ft, i.e. around the airport of a terminal-area file). d is the shortest *horizontal*
distance from the observation to the own track (a polyline, or the station) in NM; altitude
differences are what C handles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.errors import ParameterError
from core.flight import Flight
from core.geo import to_enu
from core.thinning import every_kth
from core.units import NM

MAX_VERTICES = 2000  # a long own track is thinned to at most this many vertices (distances)


@dataclass(frozen=True)
class OwnTrack:
    kind: str  # "ground" or "airborne"
    label: str  # human-readable, e.g. "ground station 52.3080, 4.7640" or "aircraft 4ca8ea"
    east_m: NDArray[np.float64]  # vertices, one for a station
    north_m: NDArray[np.float64]
    t: NDArray[np.float64] | None = None  # airborne: time at each vertex (unix s)
    alt_ft: NDArray[np.float64] | None = None  # airborne: altitude at each vertex
    icao24: str | None = None  # airborne: the aircraft whose track it is

    def distance_nm(self, east_m: NDArray[np.float64], north_m: NDArray[np.float64]
                    ) -> NDArray[np.float64]:
        """Shortest horizontal distance (NM) from each point to the track."""
        ex, ny = np.asarray(east_m, float), np.asarray(north_m, float)
        if len(self.east_m) == 1:
            return np.hypot(ex - self.east_m[0], ny - self.north_m[0]) / NM
        ax, ay = self.east_m[:-1], self.north_m[:-1]
        bx, by = self.east_m[1:], self.north_m[1:]
        dx, dy = bx - ax, by - ay
        seg2 = np.maximum(dx * dx + dy * dy, 1e-12)
        out = np.empty(len(ex))
        chunk = max(1, 4_000_000 // len(ax))
        for lo in range(0, len(ex), chunk):
            px, py = ex[lo:lo + chunk, None], ny[lo:lo + chunk, None]
            s = np.clip(((px - ax) * dx + (py - ay) * dy) / seg2, 0.0, 1.0)
            out[lo:lo + chunk] = np.sqrt(
                np.min((px - ax - s * dx) ** 2 + (py - ay - s * dy) ** 2, axis=1))
        return out / NM


def ground_station(flight: Flight, lat: float | None = None, lon: float | None = None) -> OwnTrack:
    """A station at (lat, lon), or at the file's implied reference point."""
    if lat is None or lon is None:
        lat, lon = flight.origin
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise ParameterError(f"--ground {lat},{lon}: latitude/longitude out of range")
    e, n, _ = to_enu([lat], [lon], [0.0], *flight.origin)
    return OwnTrack("ground", f"ground station {lat:.4f}, {lon:.4f}", e, n)


def airborne(flight: Flight, icao24: str) -> OwnTrack:
    """The recorded track of one aircraft of the file as the own track."""
    tr = flight.track(icao24)
    if tr.empty:
        known = ", ".join(flight.aircraft[:12])
        raise ParameterError(f"--own {icao24}: no such aircraft in {flight.path.name} "
                             f"(it has {known}{', ...' if len(flight.aircraft) > 12 else ''})")
    tr = tr.iloc[every_kth(len(tr), MAX_VERTICES)]
    icao24 = icao24.lower()
    return OwnTrack("airborne", f"aircraft {icao24}", tr["east_m"].to_numpy(),
                    tr["north_m"].to_numpy(), tr["timestamp"].to_numpy(),
                    tr["altitude"].to_numpy(), icao24)
