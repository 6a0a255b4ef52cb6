"""A flight file in parts: a folder or glob of CSV, JSON-lines or Parquet files read as one
file, for data larger than memory (:mod:`core.parts_on_dask` runs these steps on Dask).

Each step here works on one part, or on the reports of a few whole aircraft, so that it runs
anywhere and no step needs the whole file in memory:

1. :func:`part_times`: the times of a part's rows that pass the time checks, as distinct
   times and counts; their union decides which rows lie far in time from the rest
   (:func:`core.flight_times.kept_times`), as for one file.
2. :func:`clean_part`: a part cleaned as one file is (:func:`core.flight_clean.clean`),
   keeping the times the whole file keeps, with its counts and notes.
3. After a shuffle by icao24, on the reports of some aircraft, each whole:
   :func:`low_reports`, those that place the ENU origin (:func:`core.flight.implied_origin`),
   then :func:`aircraft_summary`, the aircraft in order and reduced to what the filters need
   of every one: the length of its straight climb (the mass target), its wind observations.

A part of raw Mode-S frames is refused: decoding pairs the frames of an aircraft across the
whole file.
"""

from __future__ import annotations

import glob
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from core.errors import FlightDataError, ParameterError
from core.flight import Flight, Reports, read_reports, with_enu
from core.flight_clean import CANONICAL, OPTIONAL_TEXT, checked_times, clean, in_order, per_value
from core.flight_times import KeptTimes
from core.limits import file_cap

PART_SUFFIXES = (".csv", ".jsonl", ".json", ".parquet", ".pq", ".csv.gz", ".jsonl.gz",
                 ".json.gz")
LOW_FT = 3000.0  # the low reports a part sends for the origin (implied_origin's ceilings)
GLOB_CHARS = "*?["
FRAMES_REFUSED = ("raw Mode-S frames: parts must hold decoded reports (the project CSV or "
                  "OpenSky state vectors); give the frames as one file")


def is_parts(spec: Path) -> bool:
    """Whether ``--flight`` names parts (a folder, or a glob that is not itself a file)."""
    return spec.is_dir() or (any(c in str(spec) for c in GLOB_CHARS) and not spec.exists())


def list_parts(spec: Path) -> list[Path]:
    """The part files of a folder (those with a flight file's suffix) or a glob, by name."""
    if spec.is_dir():
        found = [p for p in spec.iterdir() if p.is_file() and p.name.endswith(PART_SUFFIXES)]
    else:
        found = [Path(p) for p in glob.glob(str(spec)) if Path(p).is_file()]
    if not found:
        raise ParameterError(f"--flight {spec}: no parts there (files ending in "
                             f"{', '.join(PART_SUFFIXES)})")
    return sorted(found)


def _read_part(path: Path) -> Reports:
    """A part's rows in canonical columns (Parquet within the byte and row caps)."""
    raw = _parquet(path) if path.name.endswith((".parquet", ".pq")) else None
    return read_reports(path, raw=raw, frames_refused=FRAMES_REFUSED)


def _parquet(path: Path) -> tuple[pd.DataFrame, np.ndarray]:
    import pyarrow.parquet as pq

    try:
        size, rows = path.stat().st_size, pq.ParquetFile(path).metadata.num_rows
    except Exception as exc:  # pyarrow's errors name no common base
        raise FlightDataError(path, f"does not read as Parquet ({type(exc).__name__})"
                              ) from None
    for name, value in (("VIZ_APP_MAX_BYTES", size), ("VIZ_APP_MAX_ROWS", rows)):
        if value > file_cap(name):
            raise FlightDataError(path, f"{value:,} over the cap {name} = {file_cap(name):,}")
    table = pd.read_parquet(path)
    return table, np.arange(1, len(table) + 1)


@dataclass
class PartTimes:
    """Step 1 of a part: its distinct checked times and how many rows have each."""

    times: np.ndarray
    counts: np.ndarray


def part_times(path: Path) -> PartTimes:
    rep = _read_part(path)
    times, counts = np.unique(checked_times(rep.table, path, rep.fmt, []), return_counts=True)
    return PartTimes(times, counts)


def merged_times(parts: list[PartTimes]) -> tuple[np.ndarray, np.ndarray]:
    """The distinct times of all parts and their counts."""
    t = np.concatenate([p.times for p in parts]) if parts else np.zeros(0)
    n = np.concatenate([p.counts for p in parts]) if parts else np.zeros(0, np.int64)
    times, inverse = np.unique(t, return_inverse=True)
    return times, np.bincount(inverse, weights=n, minlength=times.size).astype(np.int64)


@dataclass
class CleanPart:
    """Step 2 of a part: its usable rows and what was said of the others."""

    table: pd.DataFrame  # canonical columns; text as plain strings, to travel between workers
    fmt: str
    rows_in: int
    dropped: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    far: list[str] = field(default_factory=list)  # the first rows set aside as far in time

    def info(self) -> CleanPart:
        """All but the rows (what the driver gathers)."""
        return CleanPart(self.table.iloc[:0], self.fmt, self.rows_in, self.dropped,
                         self.notes, self.far)


def clean_part(path: Path, kept: KeptTimes) -> CleanPart:
    rep = _read_part(path)
    table, far = clean(rep.table, path, rep.dropped, rep.fmt, rep.notes, kept, part=path.name)
    return CleanPart(travelling(table), rep.fmt, rep.rows_in, rep.dropped, rep.notes, far)


def low_reports(table: pd.DataFrame, ceiling_ft: float = LOW_FT) -> pd.DataFrame:
    """Latitude, longitude and altitude of whole aircraft's reports below ``ceiling_ft``,
    without exact duplicates: what places the origin (:func:`core.flight.implied_origin`)."""
    table = in_order(table.reset_index(drop=True), {})
    return table.loc[table["altitude"] < ceiling_ft, ["latitude", "longitude", "altitude"]]


def travelling(table: pd.DataFrame) -> pd.DataFrame:
    """The text columns as plain strings: the categories of one part are not another's."""
    table = table.copy(deep=False)
    for col in ("icao24", *OPTIONAL_TEXT):
        table[col] = table[col].astype(object).where(table[col].notna(), None).astype("string")
    return table.reset_index(drop=True)


def empty_table() -> pd.DataFrame:
    """A cleaned part's columns and types, without rows (the meta of a Dask frame)."""
    text = {"icao24", *OPTIONAL_TEXT}
    return pd.DataFrame({c: pd.Series(dtype="string" if c in text else float)
                         for c in CANONICAL})


def settled(table: pd.DataFrame, origin: tuple[float, float], dropped: dict[str, int],
            path: Path, fmt: str = "project") -> Flight:
    """Whole aircraft's cleaned rows as a :class:`Flight` like :func:`core.flight.load_flight`
    gives: in order, text as categories, in the ENU frame of ``origin``."""
    table = table.copy(deep=False)
    for col in OPTIONAL_TEXT:
        table[col] = per_value(table[col], lambda v: v)
    table = in_order(table.reset_index(drop=True), dropped)
    return Flight(frame=with_enu(table, origin), path=path, fmt=fmt, rows_in=len(table),
                  dropped=dict(dropped), origin=(float(origin[0]), float(origin[1])))


OBS_COLUMNS = ("t", "icao24", "alt_ft", "east_m", "north_m", "speed_ms", "direction_deg",
               "u_ms", "v_ms", "derived")


@dataclass
class AircraftSummary:
    """Step 3 of some whole aircraft: what the filters need of each of them."""

    aircraft: pd.DataFrame  # icao24, first_t, climb_s (climb_lengths), typecode
    observations: pd.DataFrame  # OBS_COLUMNS, their order within each aircraft
    rejected: dict[str, int]  # wind reports not used, by reason
    dropped: dict[str, int]  # exact duplicates


def aircraft_summary(table: pd.DataFrame, origin: tuple[float, float]) -> AircraftSummary:
    from core.mass.target import climb_lengths
    from core.wind.observations import wind_observations

    dropped: dict[str, int] = {}
    flight = settled(table, origin, dropped, Path("part"))
    lengths = climb_lengths(flight)
    first = flight.frame.groupby("icao24", sort=False, observed=True)["timestamp"].first()
    aircraft = pd.DataFrame({"icao24": first.index.astype(str),
                             "first_t": first.to_numpy(dtype=float),
                             "climb_s": [lengths[a] for a in first.index.astype(str)]})
    obs = wind_observations(flight)
    observations = pd.DataFrame({c: getattr(obs, c) for c in OBS_COLUMNS})
    return AircraftSummary(aircraft, observations, dict(obs.rejected), dropped)


def with_takeoff(table: pd.DataFrame, origin: tuple[float, float]) -> list[str]:
    """The aircraft among ``table``'s whose track shows a take-off window (the mass target
    when no aircraft has a straight climb, :func:`core.mass.estimate.prepare_mass_run`)."""
    from core.mass.segment import per_second, takeoff_window

    flight = settled(table, origin, {}, Path("part"))
    return [a for a in flight.aircraft if takeoff_window(per_second(flight, a)[0]) is not None]
