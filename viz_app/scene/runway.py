"""An estimate of the airport's runways from the flight file itself (no airport database).

Rule: the reports of aircraft within ``LOW_FT`` of the lowest altitude in the file and faster
than ``MIN_GS_KT`` (landing roll, take-off, short final, initial climb) are grouped by their
track folded to a runway axis (mod 180°, 10° bins). For each axis with at least ``MIN_REPORTS``
reports, their positions are projected across the axis and split where the gap exceeds
``SPLIT_M`` (parallel runways); each group with ``MIN_REPORTS`` is a runway: its centre line
runs through the group's median cross-axis offset, along the axis, over the 5th-95th
percentile of the along-axis positions of its lowest reports (at least ``MIN_LENGTH_M``).
A file without such reports gets no runway, only the airport marker at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core import Flight

LOW_FT = 300.0
MIN_GS_KT = 60.0
MIN_REPORTS = 15
SPLIT_M = 400.0
MIN_LENGTH_M = 1800.0
MAX_LENGTH_M = 4000.0


@dataclass(frozen=True)
class Runway:
    axis_deg: float  # true, in [0, 180)
    east_m: tuple[float, float]  # the two ends
    north_m: tuple[float, float]
    reports: int

    @property
    def name(self) -> str:
        a = round(self.axis_deg / 10.0) % 36 or 36
        b = (a + 18 - 1) % 36 + 1
        return f"{min(a, b):02d}/{max(a, b):02d}"


def estimate_runways(flight: Flight) -> list[Runway]:
    f = flight.frame
    if not len(f) or not flight.has("track"):
        return []
    low = f[(f["altitude"] <= f["altitude"].min() + LOW_FT) & (f["groundspeed"] >= MIN_GS_KT)
            & f["track"].notna()]
    if len(low) < MIN_REPORTS:
        return []
    axis = low["track"].to_numpy() % 180.0
    e, n = low["east_m"].to_numpy(), low["north_m"].to_numpy()
    bins = np.round(axis / 10.0).astype(int) % 18
    out: list[Runway] = []
    for b in np.unique(bins):
        sel = bins == b
        if sel.sum() < MIN_REPORTS:
            continue
        ax = float(np.degrees(np.angle(np.mean(np.exp(2j * np.radians(axis[sel]))))) / 2) % 180
        ux, uy = np.sin(np.radians(ax)), np.cos(np.radians(ax))  # along the axis (east, north)
        along = e[sel] * ux + n[sel] * uy
        across = -e[sel] * uy + n[sel] * ux
        order = np.argsort(across)
        cuts = np.flatnonzero(np.diff(across[order]) > SPLIT_M) + 1
        for group in np.split(order, cuts):
            if len(group) < MIN_REPORTS:
                continue
            c = float(np.median(across[group]))
            lo, hi = np.percentile(along[group], [5, 95])
            mid, half = 0.5 * (lo + hi), 0.5 * np.clip(hi - lo, MIN_LENGTH_M, MAX_LENGTH_M)
            ends = np.array([mid - half, mid + half])
            out.append(Runway(ax, tuple(ends * ux - c * uy), tuple(ends * uy + c * ux),
                              len(group)))
    return sorted(out, key=lambda r: -r.reports)
