"""Where every aircraft of the file is at a given time (for the meshes and the playback)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core import Flight

MAX_GAP_S = 30.0  # an aircraft is shown only when it has reports at most this far either side


@dataclass(frozen=True)
class TrafficAt:
    icao24: NDArray[np.object_]
    east_m: NDArray[np.float64]
    north_m: NDArray[np.float64]
    alt_ft: NDArray[np.float64]
    track_deg: NDArray[np.float64]


class Traffic:
    """Per-aircraft time series, kept sorted, interpolated linearly at a time."""

    def __init__(self, flight: Flight) -> None:
        f = flight.frame.sort_values(["icao24", "timestamp"], kind="stable")
        icao = f["icao24"].to_numpy(dtype=object)
        starts = np.flatnonzero(np.r_[True, icao[1:] != icao[:-1]])
        self.icao24 = icao[starts]
        self.bounds = np.append(starts, len(f))
        self.t = f["timestamp"].to_numpy(dtype=float)
        self.e = f["east_m"].to_numpy(dtype=float)
        self.n = f["north_m"].to_numpy(dtype=float)
        self.h = f["altitude"].to_numpy(dtype=float)
        trk = f["track"].to_numpy(dtype=float) if "track" in f else np.full(len(f), np.nan)
        self.trk = trk
        self.t_first = self.t[self.bounds[:-1]]
        self.t_last = self.t[self.bounds[1:] - 1]

    def at(self, t: float) -> TrafficAt:
        live = np.flatnonzero((self.t_first <= t) & (self.t_last >= t))
        rows: list[tuple[int, int, float]] = []
        for a in live.tolist():
            lo, hi = int(self.bounds[a]), int(self.bounds[a + 1])
            j = lo + int(np.searchsorted(self.t[lo:hi], t, side="right")) - 1
            j = min(max(j, lo), hi - 1)
            j2 = min(j + 1, hi - 1)
            if self.t[j2] - self.t[j] > MAX_GAP_S:
                continue
            w = 0.0 if j2 == j else (t - self.t[j]) / (self.t[j2] - self.t[j])
            rows.append((j, j2, w))
        if not rows:
            z = np.zeros(0)
            return TrafficAt(np.zeros(0, dtype=object), z, z, z, z)
        before, after, w = (np.array(c) for c in zip(*rows, strict=True))
        idx = np.array([np.searchsorted(self.bounds, jj, side="right") - 1 for jj in before])

        def lerp(a: NDArray[np.float64]) -> NDArray[np.float64]:
            return a[before] * (1 - w) + a[after] * w

        trk = self.trk[before]
        if not np.isfinite(trk).all():  # no track column: from the motion
            de, dn = self.e[after] - self.e[before], self.n[after] - self.n[before]
            trk = np.where(np.isfinite(trk), trk, np.degrees(np.arctan2(de, dn)) % 360.0)
        return TrafficAt(self.icao24[idx], lerp(self.e), lerp(self.n), lerp(self.h), trk)
