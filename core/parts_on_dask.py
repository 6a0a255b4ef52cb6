"""A flight file in parts read on Dask (``viz-app estimate --flight FOLDER``), with the same
answer as the parts joined into one file and read by :func:`core.flight.load_flight`.

The steps of :mod:`core.flight_parts` run on the workers: the parts' times, the parts cleaned,
a shuffle by icao24 (Dask's, spilling to disk past the workers' memory), and each group of
whole aircraft summarised. What comes back here is small beside the reports: counts, the low
reports that place the origin, one row per aircraft, and the wind observations (the wind
filter is one filter over every aircraft's reports in time order). The rows of the aircraft the
filters follow (the mass target, the own track) come back when asked for.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from core.errors import ParameterError
from core.flight import Flight, implied_origin, no_usable_reports, report_line
from core.flight_parts import (
    LOW_FT,
    OBS_COLUMNS,
    AircraftSummary,
    CleanPart,
    PartTimes,
    aircraft_summary,
    clean_part,
    empty_table,
    list_parts,
    low_reports,
    merged_times,
    part_times,
    settled,
    with_takeoff,
)
from core.flight_times import FAR_IN_TIME, far_note, kept_times
from core.progress import ProgressBar


def merged_counts(counts: Iterable[dict[str, int]]) -> dict[str, int]:
    """Counts by reason summed, the reasons in the order every part gave them (each part counts
    in the same order of checks, some reasons missing)."""
    dicts = [d for d in counts if d]
    total: dict[str, int] = {}
    for d in dicts:
        for why, n in d.items():
            total[why] = total.get(why, 0) + n
    before: dict[str, set[str]] = {k: set() for k in total}  # reasons given before k
    for d in dicts:
        keys = list(d)
        for i, k in enumerate(keys):
            before[k].update(keys[:i])
    order: list[str] = []
    while len(order) < len(total):  # the first-seen reason of those whose predecessors are out
        ready = [k for k in total if k not in order and before[k] <= set(order)]
        order.append(ready[0] if ready else next(k for k in total if k not in order))
    return {k: total[k] for k in order}


def _gathered(client: Any, futures: Sequence[Any], label: str) -> list[Any]:
    """The futures' results in order, with a progress bar as they finish."""
    from dask.distributed import as_completed

    bar = ProgressBar(len(futures), label)
    for i, _ in enumerate(as_completed(futures), start=1):  # type: ignore[no-untyped-call]
        bar.update(i)
    bar.close()
    return list(client.gather(futures))


def _info(part: CleanPart) -> CleanPart:
    return part.info()


def _table(part: CleanPart) -> pd.DataFrame:
    return part.table


@dataclass
class PartsFlight:
    """What the workers made of the parts; :meth:`flight_of` brings aircraft's rows back."""

    spec: Path
    paths: list[Path]
    fmt: str
    rows_in: int
    reports: int
    dropped: dict[str, int]
    notes: tuple[str, ...]
    origin: tuple[float, float]
    aircraft: pd.DataFrame  # icao24, first_t, climb_s; in file order
    observations: Any  # core.wind.observations.WindObservations
    frame: Any  # the cleaned rows on the workers, shuffled by icao24 (a Dask DataFrame)
    client: Any

    def report(self) -> str:
        """One line, as :meth:`core.flight.Flight.report` for one file."""
        return report_line(f"{self.spec}: {len(self.paths)} parts, {self.fmt} format, "
                           f"{self.reports} reports of {len(self.aircraft)} aircraft",
                           self.dropped, self.notes)

    @property
    def names(self) -> list[str]:
        return list(self.aircraft["icao24"])

    def flight_of(self, names: Sequence[str]) -> Flight:
        """The aircraft ``names`` as a :class:`Flight` (a file of them alone, with this file's
        origin and counts)."""
        f = self.frame
        rows = f[f["icao24"].isin(list(names))].compute() if names else empty_table()
        flight = settled(rows, self.origin, {}, self.spec, self.fmt)
        return dataclasses.replace(flight, rows_in=self.rows_in, dropped=dict(self.dropped),
                                   notes=self.notes)

    def target(self, target: str | None, fallback: bool) -> str | None:
        """The mass target as :func:`core.mass.estimate.prepare_mass_run` picks it in one file:
        ``target`` when given, else the longest straight climb (ties: first in the file), else
        (``fallback``) the first aircraft with a take-off window."""
        names = self.names
        if target is not None:
            target = target.strip().lower()
            if target not in names:
                raise ParameterError(f"--target {target} not in the file; aircraft there: "
                                     + ", ".join(names[:20]))
            return target
        climb = self.aircraft["climb_s"].to_numpy()
        if climb.size and climb.max() > 0:
            return str(names[int(np.argmax(climb))])  # argmax: the first of the longest
        if not fallback:
            return None
        from dask.delayed import delayed

        found = self.client.compute([delayed(with_takeoff)(p, self.origin)
                                     for p in self.frame.to_delayed()])
        takeoff = {a for part in _gathered(self.client, found, "looking for a take-off")
                   for a in part}
        return next((a for a in names if a in takeoff), None)


def read_parts(spec: Path, client: Any) -> PartsFlight:
    """Read the parts ``spec`` names (:func:`core.flight_parts.list_parts`) on ``client``."""
    import dask.dataframe as dd
    from dask.delayed import delayed

    paths = list_parts(spec)
    times: list[PartTimes] = _gathered(client, client.map(part_times, paths, pure=False),
                                       f"reading {len(paths)} parts: their times")
    kept = kept_times(*merged_times(times))
    cleaned = client.map(clean_part, paths, kept=kept, pure=False)
    infos: list[CleanPart] = _gathered(client, client.map(_info, cleaned),
                                       f"reading {len(paths)} parts: their rows")
    dropped = merged_counts(p.dropped for p in infos)
    kept_rows = sum(p.rows_in for p in infos) - sum(dropped.values())
    if kept_rows == 0:
        raise no_usable_reports(spec, dropped)
    frame = dd.from_delayed(client.map(_table, cleaned), meta=empty_table(),
                            verify_meta=False).shuffle("icao24").persist()
    del cleaned
    origin = _origin(client, frame)
    summaries: list[AircraftSummary] = _gathered(
        client, client.compute([delayed(aircraft_summary)(p, origin)
                                for p in frame.to_delayed()]),
        "summarising the aircraft")
    for s in summaries:
        for why, n in s.dropped.items():
            dropped[why] = dropped.get(why, 0) + n
    aircraft = pd.concat([s.aircraft for s in summaries]).sort_values(
        ["first_t", "icao24"], kind="mergesort").reset_index(drop=True)
    notes = list(dict.fromkeys(n for p in infos for n in p.notes))
    far = [name for p in infos for name in p.far]
    if far:
        notes.append(far_note(far, dropped.get(FAR_IN_TIME, 0),
                              kept))
    return PartsFlight(
        spec=spec, paths=paths, fmt="/".join(dict.fromkeys(p.fmt for p in infos)),
        rows_in=sum(p.rows_in for p in infos),
        reports=kept_rows - sum(s.dropped.get("exact duplicates", 0) for s in summaries),
        dropped=dropped, notes=tuple(notes), origin=origin, aircraft=aircraft,
        observations=_observations(summaries), frame=frame, client=client)


def _origin(client: Any, frame: Any) -> tuple[float, float]:
    """:func:`core.flight.implied_origin` of the whole file, from its low reports (from all
    its reports when fewer than 10 are low: then all their positions come here)."""
    from dask.delayed import delayed

    def low(ceiling_ft: float) -> pd.DataFrame:
        return pd.concat(_gathered(client, client.compute(
            [delayed(low_reports)(p, ceiling_ft) for p in frame.to_delayed()]),
            "placing the origin"))

    table = low(LOW_FT)
    return implied_origin(table if len(table) >= 10 else low(np.inf))


def _observations(summaries: list[AircraftSummary]) -> Any:
    """The wind observations of every aircraft in the order of one file's (time, then
    icao24; each aircraft's own order kept)."""
    from core.wind.observations import WindObservations

    obs = pd.concat([s.observations for s in summaries], ignore_index=True)
    codes, _ = pd.factorize(obs["icao24"].astype(str), sort=True)
    order = np.lexsort((codes, obs["t"].to_numpy(dtype=float)))
    obs = obs.iloc[order]
    arrays = {c: obs[c].to_numpy(dtype=object if c == "icao24" else
                                 bool if c == "derived" else float) for c in OBS_COLUMNS}
    return WindObservations(**arrays, rejected=merged_counts(s.rejected for s in summaries))
