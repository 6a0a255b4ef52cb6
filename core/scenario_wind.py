"""The known wind of the simulated terminal-area hour (:mod:`core.scenario_tma`).

Truth profile (``t`` s since :data:`T0`, ``h`` ft, clipped at 0):
speed = (16 + 4 t/3600) ((h + 1000)/11000)^0.35 + 3 (1 − t/7200) exp(−((h − 2500)/1200)²) m/s
(power law plus a low-level jet that weakens), direction FROM = 225 + 4.5 h/1000 + 15 t/3600
deg (veering 45° over 10,000 ft and 15° over the hour).

The hour starts at :data:`T0` = 2024-06-01 12:00:00 UTC. The truth table a scenario writes beside
its reports has it every ``TRUTH_EVERY_S`` s and every ``TRUTH_STEP_FT`` ft up to
``TRUTH_TOP_FT``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from core.vectors import uv_from_speed_direction

T0 = 1_717_243_200.0  # s, 2024-06-01 12:00:00 UTC
TRUTH_EVERY_S = 60
TRUTH_STEP_FT = 500.0
TRUTH_TOP_FT = 20000.0
TRUTH_COLUMNS = ("timestamp", "altitude_ft", "wind_speed_ms", "wind_direction_deg")


def truth_speed_direction(t_s: np.ndarray | float, alt_ft: np.ndarray | float
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Truth wind speed (m/s) and FROM direction (deg, [0, 360)) at ``t_s`` s since T0."""
    t = np.asarray(t_s, dtype=float)
    h = np.maximum(np.asarray(alt_ft, dtype=float), 0.0)
    speed = ((16.0 + 4.0 * t / 3600.0) * ((h + 1000.0) / 11000.0) ** 0.35
             + 3.0 * (1.0 - t / 7200.0) * np.exp(-(((h - 2500.0) / 1200.0) ** 2)))
    direction = (225.0 + 4.5 * h / 1000.0 + 15.0 * t / 3600.0) % 360.0
    return speed, direction


def truth_uv(t_s: np.ndarray | float, alt_ft: np.ndarray | float
             ) -> tuple[np.ndarray, np.ndarray]:
    """East, north components (m/s, the direction the air moves TOWARD) of the truth wind."""
    s, d = truth_speed_direction(t_s, alt_ft)
    return uv_from_speed_direction(s, d)


def truth_profile(duration_s: int = 3600, t0: float = T0) -> pd.DataFrame:
    """The truth profile table: every 60 s (0..duration), every 500 ft (0..20,000 ft)."""
    times = np.arange(0.0, duration_s + 1.0, TRUTH_EVERY_S)
    alts = np.arange(0.0, TRUTH_TOP_FT + 1.0, TRUTH_STEP_FT)
    tt, hh = np.meshgrid(times, alts, indexing="ij")
    s, d = truth_speed_direction(tt.ravel(), hh.ravel())
    return pd.DataFrame({"timestamp": t0 + tt.ravel(), "altitude_ft": hh.ravel(),
                         "wind_speed_ms": np.round(s, 3), "wind_direction_deg": np.round(d, 2)})
