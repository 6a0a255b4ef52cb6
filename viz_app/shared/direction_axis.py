"""The direction plot of a wind profile without a jump at north.

A direction is drawn mod 360, so a profile that turns through north (350° at one bin, 10° at
the next) would cross the whole plot. The profile is unwrapped over altitude instead; where it
then leaves 0–360 the axis is a 360° window centred on it, its ticks labelled mod 360, and every
other direction drawn there (reports, truth, prior) is placed in that window. A profile that
turns by more than a whole turn over its altitudes (directions of a calm, where the wind has no
direction to speak of) cannot fit one window: its line is broken where it leaves the window,
never drawn across it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TICK_DEG = 90.0
GAP = np.array([np.nan])  # between two polygons of one plotly trace


@dataclass(frozen=True)
class DirectionAxis:
    """Where a profile's directions are drawn: ``lo`` to ``lo + 360`` (deg)."""

    lo: float

    def place(self, deg: np.ndarray) -> np.ndarray:
        """``deg`` moved by whole turns into the window."""
        return self.lo + np.mod(np.asarray(deg, dtype=float) - self.lo, 360.0)

    def layout(self) -> dict:
        """The plotly x-axis settings: range and ticks labelled mod 360."""
        first = np.ceil(self.lo / TICK_DEG) * TICK_DEG
        ticks = np.arange(first, self.lo + 360.0 + 1e-9, TICK_DEG)
        return dict(range=[self.lo, self.lo + 360.0], tickvals=ticks.tolist(),
                    ticktext=[f"{t % 360.0:.0f}" for t in ticks])


def _cuts(x: np.ndarray, jump_deg: float) -> np.ndarray:
    """Where a line of directions leaves the window: the rows after a jump of over
    ``jump_deg``."""
    return np.flatnonzero(np.abs(np.diff(x)) > jump_deg) + 1


def with_breaks(x: np.ndarray, y: np.ndarray, jump_deg: float = 180.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """The line (x, y) with a gap (NaN) wherever x jumps by more than ``jump_deg``."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    cut = _cuts(x, jump_deg)
    return np.insert(x, cut, np.nan), np.insert(y, cut, np.nan)


def band_polygons(x: np.ndarray, half: np.ndarray, y: np.ndarray, jump_deg: float = 180.0
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The ±``half`` band around the line (x, y) as one polygon per stretch between the line's
    gaps (:func:`with_breaks`), NaN between polygons (plotly fills each)."""
    x, half, y = (np.asarray(a, dtype=float) for a in (x, half, y))
    cut = _cuts(x, jump_deg)
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    for part in np.split(np.arange(len(x)), cut):
        xs += [x[part] - half[part], (x[part] + half[part])[::-1], GAP]
        ys += [y[part], y[part][::-1], GAP]
    return np.concatenate(xs)[:-1], np.concatenate(ys)[:-1]


def unwrapped_profile(deg: np.ndarray, half_band: np.ndarray, axis: DirectionAxis | None = None
                      ) -> tuple[np.ndarray, DirectionAxis]:
    """The profile's directions unwrapped over altitude (their mean within 0–360) and the axis
    that holds them with their ± ``half_band``: 0–360 when it can, else centred on them; or,
    given an ``axis`` (another profile's, on the same plot), placed in it."""
    d = np.asarray(deg, dtype=float)
    ok = np.isfinite(d)
    out = d.copy()
    if ok.any():
        out[ok] = np.degrees(np.unwrap(np.radians(d[ok])))
        out[ok] -= 360.0 * np.floor(np.mean(out[ok]) / 360.0)
    if axis is not None:
        return axis.place(out), axis
    lo_edge, hi_edge = np.nanmin(out - half_band, initial=0.0), np.nanmax(out + half_band,
                                                                           initial=360.0)
    if (lo_edge >= 0.0 and hi_edge <= 360.0) or not ok.any():
        return out, DirectionAxis(0.0)
    centre = np.round(0.5 * (np.nanmin(out[ok]) + np.nanmax(out[ok])) / 10.0) * 10.0
    axis = DirectionAxis(float(centre - 180.0))
    return axis.place(out), axis  # unchanged where the profile fits the window
