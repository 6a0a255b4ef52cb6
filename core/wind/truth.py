"""A known wind profile beside a simulated flight, to compare the estimate against.

``F.csv`` (or ``F.csv.gz``) may have ``F_wind_truth.csv`` beside it (:func:`truth_path`;
``viz-app simulate --scenario tma`` writes one): long format, columns ``timestamp`` (unix s),
``altitude_ft``, ``wind_speed_ms``,
``wind_direction_deg`` (FROM). The truth at a time is the row block at or before it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from core.errors import FlightDataError
from core.vectors import uv_from_speed_direction

COLUMNS = ("timestamp", "altitude_ft", "wind_speed_ms", "wind_direction_deg")
SUFFIX = "_wind_truth.csv"


@dataclass(frozen=True)
class WindTruthTable:
    t: NDArray[np.float64]  # (nt,) unix s
    alt_ft: NDArray[np.float64]  # (na,)
    speed_ms: NDArray[np.float64]  # (nt, na)
    direction_deg: NDArray[np.float64]  # (nt, na), FROM

    def at(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Speed (m/s) and direction (deg FROM) on :attr:`alt_ft` at time ``t``."""
        i = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 1))
        return self.speed_ms[i], self.direction_deg[i]

    def vector_error(self, t: float, alt_ft: NDArray[np.float64], u: NDArray[np.float64],
                     v: NDArray[np.float64]) -> NDArray[np.float64]:
        """|estimate − truth| (m/s) at altitudes ``alt_ft`` (linear in altitude) and time ``t``."""
        s, d = self.at(t)
        tu, tv = uv_from_speed_direction(s, d)
        return np.hypot(u - np.interp(alt_ft, self.alt_ft, tu),
                        v - np.interp(alt_ft, self.alt_ft, tv))


def truth_path(flight_path: str | Path) -> Path:
    """Where the truth of a flight file lies: ``F.csv``, ``F.csv.gz``, ``F.jsonl`` →
    ``F_wind_truth.csv`` beside it (the one naming rule, for writing and for reading)."""
    p = Path(flight_path)
    return p.with_name(Path(p.name.removesuffix(".gz")).stem + SUFFIX)


def truth_beside(flight_path: str | Path) -> WindTruthTable | None:
    """The truth table beside a flight file, or None when there is none."""
    path = truth_path(flight_path)
    if not path.exists():
        return None
    try:
        table = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as exc:
        raise FlightDataError(path, f"wind truth does not read ({exc})") from None
    missing = [c for c in COLUMNS if c not in table.columns]
    if missing:
        raise FlightDataError(path, f"wind truth without column(s) {', '.join(missing)}")
    for column in COLUMNS:
        values = pd.to_numeric(table[column], errors="coerce")
        if values.isna().any():
            row = int(np.flatnonzero(values.isna().to_numpy())[0]) + 2
            raise FlightDataError(path, "wind truth value does not parse", row=row, column=column)
        table[column] = values
    table = table.sort_values(["timestamp", "altitude_ft"])
    times = np.unique(table["timestamp"].to_numpy(float))
    alts = np.unique(table["altitude_ft"].to_numpy(float))
    if len(table) != len(times) * len(alts):
        raise FlightDataError(path, "wind truth must have every altitude at every timestamp")
    shape = (len(times), len(alts))
    return WindTruthTable(times, alts, table["wind_speed_ms"].to_numpy(float).reshape(shape),
                          table["wind_direction_deg"].to_numpy(float).reshape(shape))
