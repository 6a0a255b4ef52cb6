"""The canonical columns of a flight table and the cleaning every reader's table goes through:
bad rows dropped and counted by reason (:attr:`core.flight.Flight.dropped`), text columns as
categories, rows in a fixed order.

A file is cleaned whole (:func:`clean`, then :func:`in_order`); a part of a larger file
(:mod:`core.flight_parts`) the same way, with the times the whole file keeps given, and
without the errors that only the whole file can decide (a column empty in every row).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from core.errors import FlightDataError, count_dropped
from core.flight_files import REQUIRED
from core.flight_times import KeptTimes, parse_time, set_aside_far_times, unix_seconds
from core.limits import UNIX_S_MAX

OPTIONAL_TEXT = ("callsign", "typecode", "temperature_source")
OPTIONAL_NUMERIC = (
    "groundspeed", "track", "vertical_rate", "tas", "heading", "nacp", "nacv",
    "wind_speed", "wind_direction", "mass", "thrust_setting", "temperature", "onground",
)
# The on-ground flag as traffic and OpenSky write it (bool, or text; t/f from SQL): 1 on the
# ground, 0 not.
FLAG_WORDS = {"true": 1.0, "false": 0.0, "t": 1.0, "f": 0.0, "1": 1.0, "0": 0.0, "1.0": 1.0,
              "0.0": 0.0}
# Cells that mean "no value" as other tools write them (pandas, R, SQL, Python, spreadsheets):
# missing, so a row keeps its other values. Any other text in a number column does not parse.
MISSING_WORDS = ("", "nan", "-nan", "na", "n/a", "#n/a", "<na>", "null", "none", "nil")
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


def count_rows(dropped: dict[str, int], why: str, bad: pd.Series,
               lines: pd.Series | np.ndarray, path: Path, column: str, *,
               fatal_if_all: bool = True) -> None:
    """``bad`` rows counted under ``why``; FlightDataError when every row is bad."""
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


def per_value(column: pd.Series, fn: Callable[[pd.Series], pd.Series]) -> pd.Series:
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


def is_missing_word(text: pd.Series) -> pd.Series:
    """Which cells of a text column are one of :data:`MISSING_WORDS` (any case, blanks
    around)."""
    return text.astype("string").str.strip().str.lower().isin(MISSING_WORDS).fillna(False)


def _blank_missing_words(table: pd.DataFrame) -> None:
    """The cells of :data:`MISSING_WORDS` made missing, in every column but the address: a
    number column that holds text is searched cell by cell; a typecode or callsign once per
    distinct value."""
    for col in (*REQUIRED, *OPTIONAL_NUMERIC):
        if col == "icao24" or col not in table:
            continue
        column = table[col]
        if pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column):
            continue
        missing = is_missing_word(column) & column.notna()
        if missing.any():
            table[col] = column.astype(object).where(~missing, np.nan)
    for col in ("callsign", "typecode"):
        if col in table:
            table[col] = per_value(table[col], lambda v: v.where(~is_missing_word(v)))


def _clean_icao24(column: pd.Series) -> tuple[pd.Series, pd.Series]:
    """Addresses stripped and in lower case, and whether each is 6 hex digits (tested once
    per distinct address)."""
    codes, uniques = _distinct(column)
    clean = uniques.astype("string").str.strip().str.lower()
    ok = clean.str.fullmatch(r"[0-9a-f]{6}").fillna(False).to_numpy(dtype=bool)
    values = np.append(clean.to_numpy(dtype=object, na_value=pd.NA), pd.NA)
    return (pd.Series(pd.array(values[codes], dtype="string"), index=column.index),
            pd.Series(np.append(ok, False)[codes], index=column.index))


class _Rejects:
    """The rows kept so far; ``reject`` drops and counts more. A whole file that loses every
    row to one reason is refused with that reason; a part (``whole=False``) is not."""

    def __init__(self, table: pd.DataFrame, path: Path, dropped: dict[str, int],
                 whole: bool) -> None:
        self.lines, self.path, self.dropped, self.whole = table["line"], path, dropped, whole
        self.keep = pd.Series(True, index=table.index)

    def __call__(self, why: str, bad: pd.Series, column: str) -> None:
        bad = bad & self.keep
        if not bad.any():
            return
        if self.whole and int(bad.sum()) == int(self.keep.sum()):
            first = int(self.lines[bad].iloc[0])
            raise FlightDataError(self.path, f"{why} in every remaining row",
                                  row=first or None, column=column)
        count_dropped(self.dropped, why, int(bad.sum()))
        self.keep &= ~bad


def _check_times(table: pd.DataFrame, reject: _Rejects, fmt: str, notes: list[str]) -> None:
    """Required columns present, timestamps parsed (in unix seconds) and in range."""
    for col in REQUIRED:
        if reject.whole and table[col].isna().all():
            raise FlightDataError(reject.path, "column has no values", column=col)
        reject(f"missing {col}", table[col].isna(), col)
    if fmt != "modes":
        parsed = parse_time(table["timestamp"])
        reject("timestamp does not parse", parsed.isna() & table["timestamp"].notna(),
               "timestamp")
        table["timestamp"] = unix_seconds(parsed, notes)
    t = table["timestamp"].to_numpy(dtype=float)
    with np.errstate(invalid="ignore"):
        reject("timestamp not finite", pd.Series(np.isinf(t), index=table.index), "timestamp")
        reject("timestamp out of range [1970, 2100)",
               pd.Series((t < 0.0) | (t >= UNIX_S_MAX), index=table.index), "timestamp")


def checked_times(table: pd.DataFrame, path: Path, fmt: str, notes: list[str]
                  ) -> np.ndarray:
    """The times of the rows of a part that pass the time checks (what the rule on far times
    counts, :func:`core.flight_times.kept_times`)."""
    table = table.copy(deep=False)
    reject = _Rejects(table, path, {}, whole=False)
    _check_times(table, reject, fmt, notes)
    return table["timestamp"].to_numpy(dtype=float)[reject.keep.to_numpy()]


def clean(table: pd.DataFrame, path: Path, dropped: dict[str, int], fmt: str,
          notes: list[str], kept: KeptTimes | None = None, part: str | None = None
          ) -> tuple[pd.DataFrame, list[str]]:
    """The usable rows in canonical columns and types (not yet in order, :func:`in_order`),
    and the rows set aside as far in time, named. ``kept`` and ``part`` (its name): the table
    is a part of a larger file that keeps these times."""
    table = table.copy(deep=False)  # new columns replace, never overwrite, the caller's
    reject = _Rejects(table, path, dropped, whole=part is None)
    _blank_missing_words(table)
    _check_times(table, reject, fmt, notes)
    far = set_aside_far_times(table, reject.keep, table["line"], dropped,
                              notes if part is None else None, kept,
                              "" if part is None else f"{part} ")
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
        table[col] = (per_value(table[col], lambda v: v.astype("string").str.strip())
                      if col in table else pd.Series(pd.Categorical.from_codes(
                          np.full(len(table), -1), categories=pd.Index([], dtype=object)),
                          index=table.index))
    table["typecode"] = per_value(table["typecode"], lambda v: v.str.upper())
    table = table[reject.keep].drop(columns="line")
    return table[list(CANONICAL)], far


def in_order(table: pd.DataFrame, dropped: dict[str, int]) -> pd.DataFrame:
    """Exact duplicates dropped (counted) and the rows sorted by time, then by every column, so
    that a shuffled file gives the same table. When no two rows share a (time, aircraft), the
    first two keys decide and no row is a duplicate. Within one aircraft the order is the same
    whichever other aircraft the table holds."""
    codes, _ = pd.factorize(table["icao24"], sort=True)
    t = table["timestamp"].to_numpy(dtype=float)
    order = np.lexsort((codes, t))
    ties = (np.diff(t[order]) == 0) & (np.diff(codes[order]) == 0)
    if not ties.any():
        return table.iloc[order].reset_index(drop=True)
    before = len(table)
    table = table.drop_duplicates()
    count_dropped(dropped, "exact duplicates", before - len(table))
    table = table.sort_values(list(CANONICAL), kind="mergesort", na_position="last")
    return table.reset_index(drop=True)
