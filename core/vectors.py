"""Angles and horizontal vectors: the one place for wraps, courses and wind components.

Conventions of the whole project: angles in degrees clockwise from true north; a course
(track, heading) is the direction a vector points TO, ``east = |v| sin(course)``,
``north = |v| cos(course)``; a wind direction is where the wind comes FROM (meteorology), so
its components are those of the opposite course.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def wrap_deg(angle: ArrayLike) -> NDArray[np.float64]:
    """Angles to [-180, 180)."""
    return (np.asarray(angle) + 180.0) % 360.0 - 180.0


def angle_diff_deg(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Absolute circular difference (deg, 0..180)."""
    return np.abs(wrap_deg(np.asarray(a) - np.asarray(b)))


def course_deg(east: ArrayLike, north: ArrayLike) -> NDArray[np.float64]:
    """The course [0, 360) a vector (east, north) points to."""
    return np.degrees(np.arctan2(east, north)) % 360.0


def components(speed: ArrayLike, course: ArrayLike
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """East and north components of a vector of ``speed`` pointing to ``course`` (deg)."""
    rad = np.radians(course)
    s = np.asarray(speed)
    return s * np.sin(rad), s * np.cos(rad)


def uv_from_speed_direction(speed: ArrayLike, direction_from_deg: ArrayLike
                            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """East/north components of a wind of ``speed`` coming FROM ``direction_from_deg``."""
    rad = np.radians(direction_from_deg)
    s = np.asarray(speed)
    return -s * np.sin(rad), -s * np.cos(rad)


def speed_direction_from_uv(u: ArrayLike, v: ArrayLike
                            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Speed and FROM direction in [0, 360) of the east/north wind components."""
    u, v = np.asarray(u), np.asarray(v)
    return np.hypot(u, v), np.degrees(np.arctan2(-u, -v)) % 360.0
