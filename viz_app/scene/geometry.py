"""Scene coordinates and colours (see the package docstring for the frame)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.units import NM

KFT_PER_UNIT = 1.0  # vertical: one scene unit per 1,000 ft

# altitude colour map (ft → RGB), a perceptually ordered blue-green-yellow-orange ramp
_ALT_STOPS_FT = np.array([0.0, 2000.0, 4000.0, 7000.0, 10000.0, 20000.0, 40000.0])
_ALT_RGB = np.array([[120, 60, 170], [40, 110, 200], [20, 170, 170], [110, 200, 80],
                     [240, 200, 40], [240, 120, 40], [200, 40, 40]], dtype=float)


def to_scene(east_m: ArrayLike, north_m: ArrayLike, alt_ft: ArrayLike) -> NDArray[np.float32]:
    """(N, 3) scene points: NM east, NM north, thousands of feet up."""
    e = np.asarray(east_m, dtype=float) / NM
    n = np.asarray(north_m, dtype=float) / NM
    z = np.asarray(alt_ft, dtype=float) / 1000.0 / KFT_PER_UNIT
    return np.stack([e, n, z], axis=-1).astype(np.float32)


def altitude_rgb(alt_ft: ArrayLike) -> NDArray[np.uint8]:
    """(N, 3) uint8 colours of altitudes (ft)."""
    h = np.asarray(alt_ft, dtype=float)
    rgb = np.stack([np.interp(h, _ALT_STOPS_FT, _ALT_RGB[:, c]) for c in range(3)], axis=-1)
    return rgb.astype(np.uint8)


def ramp_rgb(frac: ArrayLike) -> NDArray[np.uint8]:
    """Green (0) → amber → red (1): certainty of an estimate."""
    f = np.clip(np.asarray(frac, dtype=float), 0.0, 1.0)
    stops = np.array([0.0, 0.5, 1.0])
    rgb = np.array([[40, 190, 90], [240, 180, 30], [220, 50, 50]], dtype=float)
    return np.stack([np.interp(f, stops, rgb[:, c]) for c in range(3)], axis=-1).astype(np.uint8)


def yaw_wxyz(track_deg: ArrayLike) -> NDArray[np.float32]:
    """Quaternions (w, x, y, z) turning the mesh's +x nose to a true track (deg from north)."""
    yaw = np.radians(90.0 - np.asarray(track_deg, dtype=float))  # ENU: from east, anticlockwise
    half = 0.5 * yaw
    q = np.zeros((*np.shape(yaw), 4))
    q[..., 0], q[..., 3] = np.cos(half), np.sin(half)
    return q.astype(np.float32)
