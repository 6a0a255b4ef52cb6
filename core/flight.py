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
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from core.errors import FlightDataError, count_dropped
from core.flight_files import FRAME_COLUMNS, REQUIRED, read_bytes, read_csv, read_json_lines
from core.flight_times import parse_time, set_aside_far_times, unix_seconds
from core.geo import to_enu
from core.limits import UNIX_S_MAX
from core.units import FPM, FT, KT

OPTIONAL_TEXT = ("callsign", "typecode", "temperature_source")
OPTIONAL_NUMERIC = (
    "groundspeed", "track", "vertical_rate", "tas", "heading", "nacp", "nacv",
    "wind_speed", "wind_direction", "mass", "thrust_setting", "temperature", "onground",
)
# The on-ground flag as traffic and OpenSky write it (bool, or text): 1 on the ground, 0 not.
FLAG_WORDS = {"true": 1.0, "false": 0.0, "1": 1.0, "0": 0.0, "1.0": 1.0, "0.0": 0.0}
CANONICAL: tuple[str, ...] = REQUIRED + OPTIONAL_TEXT + OPTIONAL_NUMERIC

# Plausibility limits; a value outside drops its row (counted under the column's name).
LIMITS: dict[str, tuple[float, float]] = {
    "latitude": (-90.0, 90.0),
    "longitude": (-180.0, 180.0),
    "altitude": (-2000.0, 60000.0),
    "groundspeed": (0.0, 1000.0),
    "tas": (0.0, 1000.0),
    "track": (-360.0, 360.0),
    "heading": (-360.0, 360.0),
    "vertical_rate": (-20000.0, 20000.0),
    "wind_speed": (0.0, 400.0),
    "wind_direction": (-360.0, 360.0),
    "nacp": (0.0, 11.0),
    "nacv": (0.0, 4.0),
    "temperature": (-100.0, 60.0),  # °C, static air temperature
    "onground": (0.0, 1.0),
}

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
        kept = len(self.frame)
        text = (f"{self.path.name}: {self.fmt} format, {kept} reports of "
                f"{self.frame['icao24'].nunique()} aircraft")
        if self.dropped:
            reasons = ", ".join(f"{n} {why}" for why, n in sorted(self.dropped.items()))
            text += f"; dropped {sum(self.dropped.values())} rows ({reasons})"
        for note in self.notes:
            text += f"; {note}"
        return text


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
    data = read_bytes(path, byte_cap)
    first = data.lstrip()[:1]
    if first == b"[":
        raise FlightDataError(path, "a JSON array; expected JSON lines (one object per line) "
                                    "or CSV")
    if first == b"{":
        raw, line_of_row = read_json_lines(path, data)
    else:
        raw, line_of_row = read_csv(path, data)
    del data
    columns = {str(c).lower().strip(): c for c in raw.columns}
    dropped: dict[str, int] = {}
    notes: list[str] = []
    frame_col = next((columns[c] for c in FRAME_COLUMNS if c in columns), None)
    if frame_col is not None:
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
        _count(dropped, "timestamp does not parse", bad_time, frames["line"], path, time_col)
        frames = frames[~bad_time]
        t = frames["timestamp"].to_numpy(dtype=float)
        out_of_range = pd.Series(~np.isfinite(t) | (t < 0.0) | (t >= UNIX_S_MAX),
                                 index=frames.index)
        _count(dropped, "timestamp out of range [1970, 2100)", out_of_range, frames["line"],
               path, time_col)
        frames = frames[~out_of_range]
        decoded, decode_dropped = decode_frames(frames, path, progress=progress)
        for why, n in decode_dropped.items():
            count_dropped(dropped, why, n)
        table, fmt = decoded, "modes"
        table["line"] = 0
    elif {"time", "lat", "lon", "baroaltitude"} <= set(columns):
        if "icao24" not in columns:
            raise FlightDataError(path, "OpenSky state vectors without the column icao24")
        table, fmt = _from_opensky(raw, columns), "opensky"
        table["line"] = line_of_row
    else:
        missing = [c for c in REQUIRED if c not in columns]
        if missing:
            raise FlightDataError(
                path, f"missing required column(s) {', '.join(missing)}; expected the project "
                      f"CSV ({', '.join(REQUIRED)}, ...), OpenSky state vectors or raw Mode-S "
                      f"frames")
        table = pd.DataFrame({c: raw[columns[c]] for c in CANONICAL if c in columns})
        table["line"] = line_of_row
        fmt = "project"
    rows_in = len(raw)
    del raw  # the table holds what is needed of it
    table = _clean(table, path, dropped, fmt, notes)
    if table.empty:
        raise FlightDataError(path, "no usable reports: every row was dropped ("
                              + ", ".join(f"{n} {why}" for why, n in dropped.items()) + ")")
    if origin is None:
        origin = implied_origin(table)
    enu = to_enu(table["latitude"].to_numpy(), table["longitude"].to_numpy(),
                 table["altitude"].to_numpy() * FT, *origin)
    table["east_m"], table["north_m"] = enu[0], enu[1]
    table["up_m"] = table["altitude"].to_numpy() * FT
    return Flight(frame=table, path=path, fmt=fmt, rows_in=rows_in,
                  dropped=dropped, origin=(float(origin[0]), float(origin[1])),
                  notes=tuple(notes))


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
            values = pd.to_numeric(values, errors="coerce") * factor
            # keep unparsable text visible to _clean: it re-parses and counts
            values = values.where(values.notna() | raw[columns[src]].isna(), np.inf)
        out[dst] = values
    return pd.DataFrame(out)


# --- cleaning ------------------------------------------------------------------------------


def _count(dropped: dict[str, int], why: str, bad: pd.Series, lines: pd.Series | np.ndarray,
           path: Path, column: str, *, fatal_if_all: bool = True) -> None:
    n = int(bad.sum())
    if n == 0:
        return
    if fatal_if_all and n == len(bad):
        first = int(np.asarray(lines)[np.argmax(bad.to_numpy())])
        raise FlightDataError(path, f"{why} in every row", row=first or None, column=column)
    count_dropped(dropped, why, n)


def _distinct(column: pd.Series) -> tuple[np.ndarray, pd.Series]:
    """Codes (-1: missing) and distinct values of a text column; categories are used as read."""
    if isinstance(column.dtype, pd.CategoricalDtype):
        return column.cat.codes.to_numpy(), pd.Series(column.cat.categories, dtype=object)
    codes, uniques = pd.factorize(column, use_na_sentinel=True)
    return codes, pd.Series(uniques, dtype=object)


def _per_value(column: pd.Series, fn: Callable[[pd.Series], pd.Series]) -> pd.Series:
    """``fn`` applied once per distinct value of a text column (a file has few aircraft and
    many rows), as a categorical column of the same index: one string per distinct value, not
    per row (10⁶ rows of a text column: 2 MB, not 61 MB). Its categories are sorted, so that
    sorting by it is sorting by the text."""
    codes, uniques = _distinct(column)
    mapped = fn(uniques).astype("string")
    new_codes, categories = pd.factorize(mapped, sort=True, use_na_sentinel=True)
    codes = np.where(codes >= 0, np.append(new_codes, -1)[codes], -1)
    return pd.Series(pd.Categorical.from_codes(codes, categories=pd.Index(categories,
                                                                           dtype=object)),
                     index=column.index)


def _clean_icao24(column: pd.Series) -> tuple[pd.Series, pd.Series]:
    """Addresses stripped and in lower case, and whether each is 6 hex digits (tested once
    per distinct address)."""
    codes, uniques = _distinct(column)
    clean = uniques.astype("string").str.strip().str.lower()
    ok = clean.str.fullmatch(r"[0-9a-f]{6}").fillna(False).to_numpy(dtype=bool)
    values = np.append(clean.to_numpy(dtype=object, na_value=pd.NA), pd.NA)
    return (pd.Series(pd.array(values[codes], dtype="string"), index=column.index),
            pd.Series(np.append(ok, False)[codes], index=column.index))


def _clean(table: pd.DataFrame, path: Path, dropped: dict[str, int], fmt: str,
           notes: list[str]) -> pd.DataFrame:
    table = table.copy(deep=False)  # new columns replace, never overwrite, the caller's
    lines = table["line"]
    keep = pd.Series(True, index=table.index)

    def reject(why: str, bad: pd.Series, column: str) -> None:
        nonlocal keep
        bad = bad & keep
        if bad.any() and int(bad.sum()) == int(keep.sum()):
            first = int(lines[bad].iloc[0])
            raise FlightDataError(path, f"{why} in every remaining row", row=first or None,
                                  column=column)
        if bad.any():
            count_dropped(dropped, why, int(bad.sum()))
            keep &= ~bad

    for col in REQUIRED:
        if table[col].isna().all():
            raise FlightDataError(path, "column has no values", column=col)
        reject(f"missing {col}", table[col].isna(), col)
    if fmt != "modes":
        parsed = parse_time(table["timestamp"])
        reject("timestamp does not parse", parsed.isna() & table["timestamp"].notna(), "timestamp")
        parsed = unix_seconds(parsed, notes)
        table["timestamp"] = parsed
    t = table["timestamp"].to_numpy(dtype=float)
    with np.errstate(invalid="ignore"):
        reject("timestamp not finite", pd.Series(np.isinf(t), index=table.index), "timestamp")
        reject("timestamp out of range [1970, 2100)",
               pd.Series((t < 0.0) | (t >= UNIX_S_MAX), index=table.index), "timestamp")
    set_aside_far_times(table, keep, lines, dropped, notes)
    icao, valid = _clean_icao24(table["icao24"])
    reject("icao24 not 6 hex digits", ~valid, "icao24")
    table["icao24"] = icao
    for col in ("latitude", "longitude", "altitude", *OPTIONAL_NUMERIC):
        if col not in table:
            table[col] = np.nan
            continue
        given = table[col].notna()
        if col == "onground":
            words = table[col].astype("string").str.strip().str.lower()
            table[col] = words.map(FLAG_WORDS).where(given, np.nan).astype(object)
            table.loc[given & table[col].isna(), col] = "?"  # counted below as not parsing
        parsed = pd.to_numeric(table[col], errors="coerce").astype(float)
        reject(f"{col} does not parse", given & ~np.isfinite(parsed.fillna(0.0)) | (
            given & parsed.isna()), col)
        table[col] = parsed
        if col in LIMITS:
            lo, hi = LIMITS[col]
            reject(f"{col} out of range [{lo:g}, {hi:g}]", (parsed < lo) | (parsed > hi), col)
    for col in OPTIONAL_TEXT:
        table[col] = (_per_value(table[col], lambda v: v.astype("string").str.strip())
                      if col in table else pd.Series(pd.Categorical.from_codes(
                          np.full(len(table), -1), categories=pd.Index([], dtype=object)),
                          index=table.index))
    table["typecode"] = _per_value(table["typecode"], lambda v: v.str.upper())
    table = table[keep].drop(columns="line")
    table = table[list(CANONICAL)]
    # Sort by time, then by every column, so a shuffled file gives the same table. When no
    # two rows share a (time, aircraft), the first two keys decide and no row is a duplicate.
    codes, _ = pd.factorize(table["icao24"], sort=True)
    t = table["timestamp"].to_numpy(dtype=float)
    order = np.lexsort((codes, t))
    ties = (np.diff(t[order]) == 0) & (np.diff(codes[order]) == 0)
    if not ties.any():
        return table.iloc[order].reset_index(drop=True)
    before = len(table)
    table = table.drop_duplicates()
    count_dropped(dropped, "exact duplicates", before - len(table))
    # Sort by time, then by every column, so a shuffled file gives the same table.
    table = table.sort_values(list(CANONICAL), kind="mergesort", na_position="last")
    return table.reset_index(drop=True)
