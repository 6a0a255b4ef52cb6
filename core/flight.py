"""Flight data in: the project CSV, OpenSky state vectors or raw Mode-S frames, detected by content.

Every format is brought to one table, :class:`Flight`, in the units of the project CSV (the
traffic/OpenSky conventions), plus a local east/north/up frame in metres. Bad rows are dropped,
counted by reason and reported; a file that cannot be read at all raises
:class:`core.errors.FlightDataError` with a one-line message naming the file, row and column.

Canonical columns (the project CSV schema, see docs/data.md):

============== ====== ==========================================================
column         unit   meaning
============== ====== ==========================================================
timestamp      s      unix time, UTC (the CSV may also give ISO 8601)
icao24         -      24-bit address, 6 lower-case hex digits
latitude       deg    WGS-84
longitude      deg    WGS-84
altitude       ft     barometric (pressure) altitude
callsign       -      optional
typecode       -      optional ICAO aircraft type designator (B737, A320, C550)
groundspeed    kt     optional
track          deg    optional, true, direction of the ground vector
vertical_rate  ft/min optional
tas            kt     optional true airspeed
heading        deg    optional, TRUE heading
nacp, nacv     -      optional ADS-B navigation accuracy categories
wind_speed     kt     optional reported wind
wind_direction deg    optional, direction the wind comes FROM
mass           kg     optional truth written by a simulator
thrust_setting -      optional truth written by a simulator
temperature    °C     optional static air temperature (BDS 4,4, or Mach and TAS)
onground       -      optional on-ground flag: true/false, 1/0 (lift-off evidence)
============== ====== ==========================================================

``temperature_source`` (text) says where a decoded temperature came from.

Added by the loader: ``east_m``, ``north_m`` (local ENU around :attr:`Flight.origin`) and
``up_m`` (barometric altitude in metres).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from core.errors import FlightDataError, count_dropped
from core.flight_clean import (  # noqa: F401  (the schema, also read from here)
    CANONICAL,
    FLAG_WORDS,
    LIMITS,
    OPTIONAL_NUMERIC,
    OPTIONAL_TEXT,
    clean,
    count_rows,
    in_order,
    is_missing_word,
)
from core.flight_files import (
    FRAME_COLUMNS,
    REQUIRED,
    WRONG_FIELDS,
    read_bytes,
    read_csv,
    read_json_lines,
)
from core.flight_times import parse_time, unix_seconds
from core.geo import to_enu
from core.limits import UNIX_S_MAX
from core.units import FPM, FT, KT

# OpenSky state-vector columns -> (canonical column, factor to the canonical unit).
OPENSKY = {
    "time": ("timestamp", 1.0),
    "icao24": ("icao24", None),
    "lat": ("latitude", 1.0),
    "lon": ("longitude", 1.0),
    "baroaltitude": ("altitude", 1.0 / FT),
    "velocity": ("groundspeed", 1.0 / KT),
    "heading": ("track", 1.0),  # OpenSky's "heading" is the true track over ground
    "vertrate": ("vertical_rate", 1.0 / FPM),
    "callsign": ("callsign", None),
    "onground": ("onground", None),
    "typecode": ("typecode", None),  # not in OpenSky's state vectors; kept where a tool adds it
}
TIME_COLUMNS = ("timestamp", "ts", "time", "mintime", "t")


@dataclass(frozen=True)
class Flight:
    """Flight reports of one or more aircraft, sorted by time, in canonical columns.

    ``frame`` must not be modified in place: the snapshots computed from it refer to it.
    """

    frame: pd.DataFrame
    path: Path
    fmt: str  # "project", "opensky" or "modes"
    rows_in: int
    dropped: Mapping[str, int] = field(default_factory=dict)
    origin: tuple[float, float] = (0.0, 0.0)  # lat, lon (deg) of the ENU frame
    notes: tuple[str, ...] = ()  # how the file was read, when it was not the plain way

    @property
    def aircraft(self) -> list[str]:
        """icao24 addresses, in order of first appearance."""
        return list(pd.unique(self.frame["icao24"]))

    def track(self, icao24: str) -> pd.DataFrame:
        """Reports of one aircraft, in time order."""
        rows = self._rows_of.get(str(icao24).lower())
        return self.frame.iloc[rows if rows is not None else []]

    @functools.cached_property
    def _rows_of(self) -> dict[str, np.ndarray]:
        # one pass over the file instead of a string comparison of every row per aircraft
        return self.frame.groupby("icao24", sort=False).indices

    def has(self, column: str) -> bool:
        """Whether the column exists and holds at least one value."""
        return column in self.frame and bool(self.frame[column].notna().any())

    def report(self) -> str:
        """One line: what was read and what was dropped, by reason."""
        return report_line(f"{self.path.name}: {self.fmt} format, {len(self.frame)} reports of "
                           f"{self.frame['icao24'].nunique()} aircraft", self.dropped,
                           self.notes)


def report_line(head: str, dropped: Mapping[str, int], notes: Sequence[str]) -> str:
    """``head``, then what was dropped, by reason, and the notes (:meth:`Flight.report`)."""
    text = head
    if dropped:
        reasons = ", ".join(f"{n} {why}" for why, n in sorted(dropped.items()))
        total = sum(dropped.values())
        text += f"; dropped {total} {'row' if total == 1 else 'rows'} ({reasons})"
    for note in notes:
        text += f"; {note}"
    return text


def no_usable_reports(path: object, dropped: Mapping[str, int]) -> FlightDataError:
    """The error of a file whose every row was dropped, with the reasons."""
    return FlightDataError(path, "no usable reports: every row was dropped ("
                           + ", ".join(f"{n} {why}" for why, n in dropped.items()) + ")")


@dataclass
class Reports:
    """A file's rows in canonical columns, before cleaning: what :func:`read_reports` gives."""

    table: pd.DataFrame  # canonical columns as read, and "line" (0: no line, decoded frames)
    fmt: str
    rows_in: int
    dropped: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def load_flight(path: str | Path, origin: tuple[float, float] | None = None,
                progress: Callable[[int, int], None] | None = None,
                byte_cap: str = "VIZ_APP_MAX_BYTES") -> Flight:
    """Read a flight file of any supported format (see module docstring).

    ``origin`` (lat, lon in deg) fixes the ENU reference; without it, :func:`implied_origin`.
    ``progress(done, total)`` is called while raw frames are decoded (the only slow format).
    ``byte_cap`` names a cap of ``core.limits.FILE_CAPS`` that the file's bytes (as stored
    and after gunzip) must also keep to, e.g. ``VIZ_APP_MAX_UPLOAD_BYTES`` for an upload.
    Raises :class:`FlightDataError` when nothing usable can be read.
    """
    path = Path(path)
    rep = read_reports(path, byte_cap, progress)
    table, rep.table = rep.table, pd.DataFrame()  # the rows as read go once they are cleaned
    table, _ = clean(table, path, rep.dropped, rep.fmt, rep.notes)
    table = in_order(table, rep.dropped)
    if table.empty:
        raise no_usable_reports(path, rep.dropped)
    if origin is None:
        origin = implied_origin(table)
    return Flight(frame=with_enu(table, origin), path=path, fmt=rep.fmt, rows_in=rep.rows_in,
                  dropped=rep.dropped, origin=(float(origin[0]), float(origin[1])),
                  notes=tuple(rep.notes))


def with_enu(table: pd.DataFrame, origin: tuple[float, float]) -> pd.DataFrame:
    """``table`` with east_m, north_m (local ENU around ``origin``) and up_m added."""
    enu = to_enu(table["latitude"].to_numpy(), table["longitude"].to_numpy(),
                 table["altitude"].to_numpy() * FT, *origin)
    table["east_m"], table["north_m"] = enu[0], enu[1]
    table["up_m"] = table["altitude"].to_numpy() * FT
    return table


def read_reports(path: Path, byte_cap: str = "VIZ_APP_MAX_BYTES",
                 progress: Callable[[int, int], None] | None = None,
                 raw: tuple[pd.DataFrame, np.ndarray] | None = None,
                 frames_refused: str | None = None) -> Reports:
    """A file's rows in canonical columns, its format detected by content; ``raw``: the
    table and line numbers when already read (a Parquet part). Raw Mode-S frames are decoded,
    or refused with the reason ``frames_refused``."""
    if raw is None:
        data = read_bytes(path, byte_cap)
        first = data.removeprefix(b"\xef\xbb\xbf").lstrip()[:1]  # after a UTF-8 BOM
        if first == b"[":
            raise FlightDataError(path, "a JSON array; expected JSON lines (one object per "
                                        "line) or CSV")
        raw = read_json_lines(path, data) if first == b"{" else read_csv(path, data)
        del data
    table, line_of_row = raw
    raw = None
    columns = {str(c).lower().strip(): c for c in table.columns}
    dropped: dict[str, int] = {}
    notes: list[str] = []
    rows_in = len(table)
    if WRONG_FIELDS in table.attrs:  # rows the CSV reader left out, counted and located
        n, first = table.attrs.pop(WRONG_FIELDS)
        count_dropped(dropped, f"{WRONG_FIELDS} (first: line {first})", n)
        rows_in += n
    frame_col = next((columns[c] for c in FRAME_COLUMNS if c in columns), None)
    if frame_col is not None and frames_refused is not None:
        raise FlightDataError(path, frames_refused)
    if frame_col is not None:
        table, fmt = _decoded(path, table, line_of_row, columns, frame_col, dropped, notes,
                              progress), "modes"
        table["line"] = 0
    elif {"time", "lat", "lon", "baroaltitude"} <= set(columns):
        if "icao24" not in columns:
            raise FlightDataError(path, "OpenSky state vectors without the column icao24")
        table, fmt = _from_opensky(table, columns), "opensky"
        table["line"] = line_of_row
    else:
        missing = [c for c in REQUIRED if c not in columns]
        if missing:
            raise FlightDataError(
                path, f"missing required column(s) {', '.join(missing)}; expected the project "
                      f"CSV ({', '.join(REQUIRED)}, ...), OpenSky state vectors or raw Mode-S "
                      f"frames")
        table = pd.DataFrame({c: table[columns[c]] for c in CANONICAL if c in columns})
        table["line"] = line_of_row
        fmt = "project"
    return Reports(table, fmt, rows_in, dropped, notes)


def _decoded(path: Path, raw: pd.DataFrame, line_of_row: np.ndarray, columns: dict[str, str],
             frame_col: str, dropped: dict[str, int], notes: list[str],
             progress: Callable[[int, int], None] | None) -> pd.DataFrame:
    """Raw Mode-S frames decoded into reports (pyModeS, :mod:`core.adsb`)."""
    from core.adsb import decode_frames  # pyModeS is only needed for raw frames

    time_col = next((columns[c] for c in TIME_COLUMNS if c in columns), None)
    if time_col is None:
        raise FlightDataError(path, f"raw frames in column '{frame_col}' but no timestamp "
                                    f"column (one of {', '.join(TIME_COLUMNS)})")
    frames = pd.DataFrame({
        "timestamp": unix_seconds(parse_time(raw[time_col]), notes),
        "frame": raw[frame_col].astype("string").str.strip(),
        "line": line_of_row,
    })
    bad_time = frames["timestamp"].isna()
    count_rows(dropped, "timestamp does not parse", bad_time, frames["line"], path, time_col)
    frames = frames[~bad_time]
    t = frames["timestamp"].to_numpy(dtype=float)
    out_of_range = pd.Series(~np.isfinite(t) | (t < 0.0) | (t >= UNIX_S_MAX),
                             index=frames.index)
    count_rows(dropped, "timestamp out of range [1970, 2100)", out_of_range, frames["line"],
               path, time_col)
    frames = frames[~out_of_range]
    decoded, decode_dropped = decode_frames(frames, path, progress=progress)
    for why, n in decode_dropped.items():
        count_dropped(dropped, why, n)
    return decoded


def implied_origin(table: pd.DataFrame) -> tuple[float, float]:
    """The reference point a file implies: where its aircraft are low, else where they are.

    The median position of the reports below 1,000 ft (in a terminal-area file: around the
    airport), or below 3,000 ft, when at least 10 reports are that low; else of all reports.
    """
    for ceiling_ft in (1000.0, 3000.0):
        low = table[table["altitude"] < ceiling_ft]
        if len(low) >= 10:
            return float(low["latitude"].median()), float(low["longitude"].median())
    return float(table["latitude"].median()), float(table["longitude"].median())


def _from_opensky(raw: pd.DataFrame, columns: dict[str, str]) -> pd.DataFrame:
    out = {}
    for src, (dst, factor) in OPENSKY.items():
        if src not in columns:
            continue
        values = raw[columns[src]]
        if factor is not None and dst != "timestamp":
            given = values.notna()
            if not pd.api.types.is_numeric_dtype(values):  # "NaN", "NULL": no value
                given &= ~is_missing_word(values)
            values = pd.to_numeric(values, errors="coerce") * factor
            # keep unparsable text visible to clean(): it re-parses and counts
            values = values.where(values.notna() | ~given, np.inf)
        out[dst] = values
    return pd.DataFrame(out)


# --- cleaning ------------------------------------------------------------------------------
