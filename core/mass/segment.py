"""Observations y_t (eq. 12) at 1 Hz for one aircraft, and the choice of its climb segment.

Per second (linear interpolation between reports at most ``MAX_GAP_S`` apart, NaN otherwise):

- position east/north (m) in a local ENU frame whose origin is the segment's first position
  (so the tangent plane and the aircraft's north agree to within ~0.1° over a segment);
- altitude z (m, barometric, as the loader's ``up_m``);
- ground velocity from groundspeed and track (interpolated as east/north components);
- vertical rate from ``vertical_rate``, else differentiated altitude (central difference);
- temperature deviation from ISA from the ``temperature`` column (static air temperature, °C)
  where known, else 0 (ISA); the segment names its source (``temperature_source``);
- wind, per second the first known of: ground − air vector (``tas`` and TRUE ``heading``, as in
  ``core.wind.observations``), the reported ``wind_speed``/``wind_direction`` (FROM), the wind
  profile given by the caller (its variance is added to σ_vw² of that observation, see
  below), else not observed (NaN). The segment names the sources its seconds used.

Wind from the wind filter's profile (neither paper does this): a flight with no air vector has
no observed wind; a profile object with ``vector_for(t, alt_ft, east_m, north_m) -> (east,
north, var_east, var_north)`` (m/s, m²/s²) gives it at the aircraft's time, altitude and place,
and the observation noise of that wind becomes σ_vw² + var (``Observation.extra_var``), so an
uncertain profile weighs little: the wind filter's variance grows with the time since its last
report (Q per second) and, as a report's R does, with the distance from its own track (α·d,
``core.wind.estimate.WindEstimate.vector_for``).

Automatic segment rule (forward climb, the paper's only use case, footnote 1 of IV-A):
a second is usable when
- the aircraft is at least ``MIN_AGL_FT`` = 1,500 ft above its lowest reported altitude (when
  that is below 5,000 ft, i.e. it was seen near the ground; else above 1,500 ft): leaves the
  take-off configuration out, where the clean polar and climb thrust do not hold;
- it climbs: the 11-s median vertical rate is at least ``MIN_CLIMB_FPM`` = 500 ft/min;
- it flies straight: the track changes by at most ``MAX_TURN_DEG_S`` = 0.5°/s over ±5 s;
- position, altitude and ground velocity are all known.
The longest run of usable seconds is taken if it lasts at least ``MIN_LENGTH_S`` = 30 s, and
cut to its first ``MAX_LENGTH_S`` = 120 s (choice "longest"). Other choices: "takeoff", the
first straight climb after lift-off, from ``TAKEOFF_MIN_AGL_FT`` = 100 ft to ``TAKEOFF_MAX_AGL_FT``
= 1,300 ft above the lowest report (take-off thrust and flap drag, ``TAKEOFF_MIN_LENGTH_S`` =
15 s at least), only for a track that shows its lift-off (``core.mass.liftoff``). The take-off
segment ends below 1,500 ft: airliners reduce to climb thrust and start to accelerate there
(Airbus's default thrust reduction altitude is 1,500 ft above the runway; ICAO's noise
abatement procedures reduce from 800 ft), and the lowest report may lie 100–300 ft above the
runway. A segment that ran on past the reduction read its last seconds with take-off thrust:
on ``sample.csv`` (take-off configuration to ~1,450 ft) the ESS fell from ~1,500 to 1 in the
last second and the answer was +12.7 % ± 43 kg; ended at 1,300 ft, ten seeds at 10,000
particles are all covered (tests/core/mass/test_collapse.py); and
the whole climb in successive pieces (:func:`successive_windows`, combined into one take-off
mass by ``core.mass.whole_climb``). A user segment is taken as given: unix
seconds, or seconds since the aircraft's first report, as its
:class:`core.mass.window.SegmentWindow` says.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import pandas as pd

from core.errors import ParameterError
from core.flight import Flight
from core.geo import to_enu
from core.mass.noise import OBSERVABLES, Observable, summarise_category
from core.mass.params import Observation
from core.mass.temperature import temperature_deviation, temperature_source
from core.mass.window import SegmentWindow
from core.timegrid import EMPTY_GAP_S, interpolate_reports, seconds_grid
from core.units import FPM, FT, KT
from core.vectors import components, uv_from_speed_direction

MAX_GAP_S = 3.0
MIN_AGL_FT = 1500.0
MIN_CLIMB_FPM = 500.0
MAX_TURN_DEG_S = 0.5
MIN_LENGTH_S = 30
MAX_LENGTH_S = 120
TAKEOFF_MIN_AGL_FT = 100.0  # ft above the lowest report: airborne, off the runway
TAKEOFF_MAX_AGL_FT = 1300.0  # ft above the lowest report: below the thrust reduction (docstring)
TAKEOFF_MIN_LENGTH_S = 15


class WindProfile(Protocol):
    def vector_for(self, t: np.ndarray, alt_ft: np.ndarray, east_m: np.ndarray,
                   north_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        ...


class NotApplicable(Exception):
    """The mass filter does not apply to this flight; ``str()`` says why, in one line."""


@dataclass(frozen=True)
class ClimbSegment:
    """One aircraft's 1 Hz observations over a climb segment."""

    icao24: str
    t0: float  # s, unix
    t1: float
    table: pd.DataFrame  # per second: t, x_m, y_m, z_m, vgx_ms, ..., var_vwx, var_vwy
    wind_source: str  # "air vector", "reported wind", "wind profile", "none"
    nacp: float | None
    nacv: float | None
    typecode: str | None
    truth_mass_kg: float | None
    truth_eta: float | None
    temperature_source: str = "ISA"  # "temperature column", "BDS 4,4", "Mach and TAS", "ISA"

    @property
    def observations(self) -> list[Observation]:
        tb = self.table
        cols = {c: tb[c].to_numpy(dtype=float) for c in ("t", *OBSERVABLES)}
        extra = np.zeros((len(tb), len(OBSERVABLES)))
        extra[:, Observable.VWX] = tb["var_vwx"].to_numpy(dtype=float)  # the profile's
        extra[:, Observable.VWY] = tb["var_vwy"].to_numpy(dtype=float)
        dT = tb["dT_k"].to_numpy(dtype=float) if "dT_k" in tb else np.zeros(len(tb))
        return [Observation(**{c: float(v[k]) for c, v in cols.items()},
                            extra_var=tuple(float(e) for e in extra[k]),
                            dT_k=float(dT[k]))
                for k in range(len(tb))]


def _interp(t: np.ndarray, v: np.ndarray, grid: np.ndarray) -> np.ndarray:
    return interpolate_reports(t, v, grid, MAX_GAP_S)


def per_second(flight: Flight, icao24: str, wind_profile: WindProfile | None = None
               ) -> tuple[pd.DataFrame, str]:
    """All seconds of one aircraft (module docstring), and the wind source used."""
    rep = flight.track(icao24).sort_values("timestamp", kind="mergesort")
    if rep.empty:
        raise ParameterError(f"no aircraft {icao24} in {flight.path.name}; aircraft there: "
                             + ", ".join(flight.aircraft[:20]))
    t = rep["timestamp"].to_numpy(dtype=float)
    grid = seconds_grid(t)

    def col(name: str) -> np.ndarray:
        return rep[name].to_numpy(dtype=float)

    out = pd.DataFrame({"t": grid})
    out["lat"] = _interp(t, col("latitude"), grid)
    lon = np.degrees(np.unwrap(np.radians(np.nan_to_num(col("longitude")))))
    lon[~np.isfinite(col("longitude"))] = np.nan
    out["lon"] = _interp(t, lon, grid)
    out["alt_ft"] = _interp(t, col("altitude"), grid)
    out["z_m"] = out["alt_ft"] * FT
    ge, gn = components(col("groundspeed") * KT, col("track"))
    out["vgx_ms"] = _interp(t, ge, grid)
    out["vgy_ms"] = _interp(t, gn, grid)
    out["track_deg"] = np.degrees(np.arctan2(out["vgx_ms"], out["vgy_ms"]))
    if np.isfinite(col("vertical_rate")).any():
        out["vz_ms"] = _interp(t, col("vertical_rate") * FPM, grid)
    else:
        out["vz_ms"] = np.gradient(out["z_m"].to_numpy()) if len(grid) > 1 else np.nan
    out["var_vwx"] = 0.0
    out["var_vwy"] = 0.0
    # wind per second, first known of: air vector, reported wind, the profile (docstring)
    gs_e, gs_n = out["vgx_ms"].to_numpy(), out["vgy_ms"].to_numpy()
    ae, an = components(col("tas") * KT, col("heading"))
    air_e = gs_e - _interp(t, ae, grid)  # paper Fig. 1: ground − air
    air_n = gs_n - _interp(t, an, grid)
    rep_e, rep_n = uv_from_speed_direction(col("wind_speed") * KT, col("wind_direction"))
    rep_e, rep_n = _interp(t, rep_e, grid), _interp(t, rep_n, grid)
    e, n = np.full(len(grid), np.nan), np.full(len(grid), np.nan)
    ve, vn = np.zeros(len(grid)), np.zeros(len(grid))
    code = np.zeros(len(grid), dtype=np.int8)
    for c, (ce, cn) in enumerate(((air_e, air_n), (rep_e, rep_n)), start=1):
        fill = (code == 0) & np.isfinite(ce) & np.isfinite(cn)
        e[fill], n[fill], code[fill] = ce[fill], cn[fill], c
    alt = out["alt_ft"].to_numpy()
    fill = (code == 0) & np.isfinite(alt)
    if wind_profile is not None and fill.any():
        east, north = (_interp(t, col(c), grid)[fill] for c in ("east_m", "north_m"))
        res = [np.asarray(r, dtype=float)
               for r in wind_profile.vector_for(grid[fill], alt[fill], east, north)]
        e[fill], n[fill] = res[0], res[1]
        ve[fill], vn[fill] = np.nan_to_num(res[2], nan=0.0), np.nan_to_num(res[3], nan=0.0)
        code[fill] = 3
    out["vwx_ms"], out["vwy_ms"], out["var_vwx"], out["var_vwy"] = e, n, ve, vn
    out["wind_code"] = code
    for name in ("nacp", "nacv", "mass", "thrust_setting"):
        out[name] = _interp(t, col(name), grid) if np.isfinite(col(name)).any() else np.nan
    out["dT_k"], out["temperature_code"] = temperature_deviation(rep, t, grid, out["z_m"])
    return out, wind_source(code)


WIND_SOURCES = ("none", "air vector", "reported wind", "wind profile")
def wind_source(codes: np.ndarray) -> str:
    """The wind sources of some seconds, the most used first: "air vector + wind profile"."""
    counts = np.bincount(np.asarray(codes, dtype=np.int64), minlength=len(WIND_SOURCES))
    used = [WIND_SOURCES[c] for c in np.argsort(-counts[1:], kind="stable") + 1 if counts[c]]
    return " + ".join(used) or "none"


def observed(sec: pd.DataFrame) -> np.ndarray:
    """Boolean per second: position, altitude and ground velocity all known."""
    return np.isfinite(sec[["lat", "lon", "z_m", "vgx_ms", "vgy_ms"]].to_numpy()).all(axis=1)


def usable_seconds(sec: pd.DataFrame, min_agl_ft: float = MIN_AGL_FT,
                   max_agl_ft: float = np.inf) -> np.ndarray:
    """Boolean per second: the automatic rule of the module docstring.

    ``min_agl_ft``/``max_agl_ft``: the height band above the lowest report (the take-off
    segment uses [``TAKEOFF_MIN_AGL_FT``, ``TAKEOFF_MAX_AGL_FT``)).
    """
    alt = sec["alt_ft"].to_numpy()
    lowest = np.nanmin(alt) if np.isfinite(alt).any() else np.nan
    ground = lowest if lowest < 5000.0 else 0.0
    high = (alt >= ground + min_agl_ft) & (alt < ground + max_agl_ft)
    vz_fpm = pd.Series(sec["vz_ms"].to_numpy() / FPM).rolling(11, center=True,
                                                              min_periods=5).median()
    climbing = vz_fpm.to_numpy() >= MIN_CLIMB_FPM
    trk = sec["track_deg"].to_numpy()
    ok_trk = np.isfinite(trk)
    unwrapped = np.full(trk.shape, np.nan)
    if ok_trk.any():
        unwrapped[ok_trk] = np.degrees(np.unwrap(np.radians(trk[ok_trk])))
    ahead = pd.Series(unwrapped).shift(-5).to_numpy()
    behind = pd.Series(unwrapped).shift(5).to_numpy()
    straight = np.abs(ahead - behind) <= MAX_TURN_DEG_S * 10.0
    return high & climbing & straight & observed(sec)


def longest_run(mask: np.ndarray) -> tuple[int, int]:
    """(start, stop) of the longest run of True (stop exclusive); (0, 0) if none."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    if starts.size == 0:
        return 0, 0
    k = int(np.argmax(stops - starts))
    return int(starts[k]), int(stops[k])


def auto_window(sec: pd.DataFrame) -> tuple[int, int] | None:
    """Row range of the automatic segment, or None when shorter than MIN_LENGTH_S."""
    start, stop = longest_run(usable_seconds(sec))
    if stop - start < MIN_LENGTH_S:
        return None
    return start, min(stop, start + MAX_LENGTH_S)


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Every run of True as (start, stop), stop exclusive, in time order."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(),
                    strict=True))


def up_to_top(alt_ft: np.ndarray) -> int:
    """How many of a track's rows (time order) count for its take-off: up to its highest, so
    that a track which goes on to land keeps its own runway; all of them when it is highest at
    its start (a descent)."""
    top = int(np.nanargmax(alt_ft))
    return top + 1 if top > 0 else len(alt_ft)


def takeoff_window(sec: pd.DataFrame) -> tuple[int, int] | None:
    """Rows of the first straight climb after lift-off, up to ``TAKEOFF_MAX_AGL_FT`` (None: none).

    Only for an aircraft seen below 5,000 ft (its lowest report is taken as the runway): the
    first run of climbing, straight, observed seconds between ``TAKEOFF_MIN_AGL_FT`` and
    ``TAKEOFF_MAX_AGL_FT`` above it, at least ``TAKEOFF_MIN_LENGTH_S`` long. Only the seconds
    up to the highest are read: a track that goes on to land has its runway at the start.
    """
    alt = sec["alt_ft"].to_numpy()
    if not np.isfinite(alt).any() or np.nanmin(alt) >= 5000.0:
        return None
    up = sec.iloc[:up_to_top(alt)]
    for start, stop in runs(usable_seconds(up, TAKEOFF_MIN_AGL_FT, TAKEOFF_MAX_AGL_FT)):
        if stop - start >= TAKEOFF_MIN_LENGTH_S:
            return start, min(stop, start + MAX_LENGTH_S)
    return None


def successive_windows(sec: pd.DataFrame) -> list[tuple[int, int]]:
    """The whole climb above ``MIN_AGL_FT`` in pieces: every straight-climb run cut into
    consecutive pieces of ``MAX_LENGTH_S`` (a last piece under ``MIN_LENGTH_S`` is left out).
    """
    out = []
    for start, stop in runs(usable_seconds(sec)):
        for a in range(start, stop, MAX_LENGTH_S):
            b = min(a + MAX_LENGTH_S, stop)
            if b - a >= MIN_LENGTH_S:
                out.append((a, b))
    return out


def climb_segment(flight: Flight, icao24: str,
                  segment: SegmentWindow | tuple[float, float] | None = None,
                  wind_profile: WindProfile | None = None,
                  choice: str = "longest") -> ClimbSegment:
    """The observations of ``icao24`` over its climb segment (automatic or given).

    ``segment``: a :class:`SegmentWindow`, or (t0, t1) in unix seconds. ``choice`` of the
    automatic segment: "longest" (the longest straight climb above ``MIN_AGL_FT``, its first
    ``MAX_LENGTH_S``) or "takeoff" (:func:`takeoff_window`).
    """
    if choice not in ("longest", "takeoff"):
        raise ParameterError(f"unknown segment choice '{choice}'; choose longest or takeoff "
                             f"(the whole climb: core.mass.whole_climb)")
    sec, _ = per_second(flight, icao24, wind_profile)
    if segment is not None:
        span = (segment if isinstance(segment, SegmentWindow)
                else SegmentWindow(float(segment[0]), float(segment[1])))
        t0, t1 = span.absolute(float(sec["t"].iloc[0]))
        inside = ((sec["t"] >= t0) & (sec["t"] <= t1)).to_numpy()
        rows = np.flatnonzero(inside & observed(sec))
        if rows.size < 2:
            raise NotApplicable(f"segment {span} holds fewer than 2 seconds with position, "
                                f"altitude and ground velocity of {icao24}")
        start, stop = int(rows[0]), int(rows[-1]) + 1
        gaps = np.diff(sec["t"].to_numpy()[start:stop])
        if gaps.size and gaps.max() > 1.0:
            raise NotApplicable(f"segment {span} spans more than {EMPTY_GAP_S:.0f} s without "
                                f"reports of {icao24}")
    elif choice == "takeoff":
        window = takeoff_window(sec)
        if window is None:
            raise NotApplicable(f"{icao24} has no straight climb of at least "
                                f"{TAKEOFF_MIN_LENGTH_S} s right after lift-off (below "
                                f"{MIN_AGL_FT:.0f} ft above its lowest report, seen below "
                                f"5,000 ft)")
        start, stop = window
    else:
        window = auto_window(sec)
        if window is None:
            raise NotApplicable(f"{icao24} has no straight climb of at least {MIN_LENGTH_S} s "
                                f"above {MIN_AGL_FT:.0f} ft")
        start, stop = window
    return segment_of_rows(flight, icao24, sec, start, stop)


def file_type(flight: Flight, icao24: str) -> str | None:
    """The type designator the file gives ``icao24`` (its most frequent, upper case), or None."""
    track = flight.track(icao24)
    if "typecode" not in track.columns:
        return None
    types = track["typecode"].dropna().astype(str).str.strip()
    types = types[types != ""]
    return str(types.mode().iloc[0]).upper() if len(types) else None


def segment_of_rows(flight: Flight, icao24: str, sec: pd.DataFrame, start: int,
                    stop: int) -> ClimbSegment:
    """The :class:`ClimbSegment` of rows [start, stop) of :func:`per_second`'s table."""
    part = sec.iloc[start:stop].reset_index(drop=True)
    lat0, lon0 = float(part["lat"].iloc[0]), float(part["lon"].iloc[0])
    enu = to_enu(part["lat"].to_numpy(), part["lon"].to_numpy(), part["z_m"].to_numpy(),
                 lat0, lon0)
    part["x_m"], part["y_m"] = enu[0], enu[1]
    typecode = file_type(flight, icao24)
    mass, eta = part["mass"].to_numpy(), part["thrust_setting"].to_numpy()
    return ClimbSegment(
        icao24=icao24, t0=float(part["t"].iloc[0]), t1=float(part["t"].iloc[-1]), table=part,
        wind_source=wind_source(part["wind_code"].to_numpy()),
        nacp=summarise_category(part["nacp"].to_numpy()),
        nacv=summarise_category(part["nacv"].to_numpy()), typecode=typecode,
        truth_mass_kg=float(np.nanmedian(mass)) if np.isfinite(mass).any() else None,
        truth_eta=float(np.nanmedian(eta)) if np.isfinite(eta).any() else None,
        temperature_source=temperature_source(part["temperature_code"].to_numpy()))


NO_CLIMB = (f"no aircraft has a straight climb of at least {MIN_LENGTH_S} s above "
            f"{MIN_AGL_FT:,.0f} ft")


def no_climb(flight: Flight) -> str:
    """:data:`NO_CLIMB`, with the reason when the file lacks the ground velocity the filter
    observes (a column without a value)."""
    frame = flight.frame
    missing = [c for c in ("groundspeed", "track")
               if c not in frame.columns or not frame[c].notna().any()]
    if not missing:
        return NO_CLIMB
    return (f"{NO_CLIMB}: the file has no {' or '.join(missing)} (the ground velocity the mass "
            f"filter observes, ADS-B velocity)")
