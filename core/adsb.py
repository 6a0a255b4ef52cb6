"""Raw Mode-S / ADS-B frames to one row per aircraft per second, decoded with pyModeS 3.

:func:`decode_frames` is what :func:`core.flight.load_flight` calls for a file of raw frames
(JSON lines or CSV with a timestamp and a hex frame). What is taken from which message:

============== ============================================ ====================================
column         source                                       note
============== ============================================ ====================================
latitude,      DF17/18 TC 9-18, 20-22 airborne position;    CPR, see "positions" below
longitude      TC 5-8 surface position
altitude       TC 9-18 (barometric, 25 ft), DF20 altitude   GNSS height (TC 20-22) is not
               reply of a confirmed address                 barometric: not used
groundspeed,   TC 19 subtype 1/2 airborne velocity;         ADS-B only (BDS 5,0's copy is used
track          TC 5-8 surface movement and track            only to check plausibility)
vertical_rate  TC 19 (barometric or GNSS source)            ft/min, up positive
tas            BDS 5,0 true airspeed; TC 19 subtype 3/4     kt
               when its airspeed is TAS
heading        BDS 6,0 magnetic heading + WMM declination   TRUE heading (core.magnetic)
temperature    BDS 4,4; else Mach (BDS 6,0) and TAS of the  °C; NaN: neither; source in
               same second (core.air_temperature)           ``temperature_source``
nacp           TC 29 (target state) / TC 31 (op. status)    last known value of the aircraft
nacv           TC 19                                        last known value of the aircraft
callsign       TC 1-4 identification; BDS 2,0               last known value of the aircraft
============== ============================================ ====================================

Choices (documented in docs/data.md):

- Frames are sorted by (timestamp, frame) and exact duplicates dropped before decoding, so that
  the stateful decoder (``pyModeS.PipeDecoder``) sees the same sequence whatever order the file
  was in: a shuffled file gives the same table.
- Positions: the PipeDecoder resolves global even/odd CPR pairs (with its bootstrap and motion
  checks) and then decodes single frames locally. It gives both halves of a pair the NEWER
  frame's position; each frame is therefore decoded again with its own CPR bits, locally against
  that position (unambiguous within 180 NM airborne, 45 NM surface), so every frame carries the
  position it encodes at its own time (the difference reached ~1 km on the BAW3AK file).
  Surface frames are decoded locally against the nearest airborne position in time (within
  30 min); an aircraft never seen airborne gets no surface positions.
- Heading: BDS 6,0 is MAGNETIC. TRUE heading = magnetic + World Magnetic Model declination
  (:func:`core.magnetic.declination_deg`, +1.7° at Toulouse in June 2024) at the row's position
  and date, per second after the merge (it changes far less than 0.35° within a second).
- Comm-B BDS 5,0 / 6,0 (DF20/21) are used only when their address is confirmed by the
  aircraft's own ADS-B (pyModeS ``icao_verified``) and pass pyModeS' cross-checks. Each is then
  checked against the ADS-B velocity nearest in time (within 10 s): BDS 5,0 groundspeed within
  20 kt and true track within 20° of ADS-B, and TAS within 200 kt of the groundspeed (no
  wind is stronger); BDS 6,0 heading within 45° of the ADS-B track (drift angle). A frame that
  fits both registers (``bds_candidates``) is kept only when exactly one reading passes these
  checks; without an ADS-B velocity nearby it is dropped.
- 1 Hz merge, on integer seconds t (unix s): latitude, longitude and altitude are interpolated
  linearly in time to t between the reports just before and just after t, if those are at most
  ``max_gap_s`` (5 s) apart; every other per-second value is the last valid report in
  [t - ``hold_s``, t] (3 s: older values are not carried forward). ``nacp``, ``nacv`` and
  ``callsign`` describe the equipment or flight: the last known value is carried to every row of
  the aircraft (and the first known back to rows before it).
- Rows exist only where latitude, longitude and altitude are known. Frames whose content falls
  in no emitted row are counted as dropped ("no position for that aircraft and second").
  Frames that carry nothing the table has a column for (squawk, all-call, selected altitude,
  capability reports, DF0/4/5/11/16) are merged away silently: they are not errors.
- A file whose frames give no position at all (a Comm-B-only recording) is a FlightDataError.

``dropped`` counts frames by reason; every count is a number of input frames.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from core.adsb_positions import aircraft_grid, surface_positions
from core.air_temperature import SAME_SECOND_S, add_temperature, bds44_temperature
from core.errors import FlightDataError
from core.errors import count_dropped as _add
from core.magnetic import declination_deg
from core.vectors import angle_diff_deg

HOLD_S = 3.0  # s, oldest report carried into a second
MAX_GAP_S = 5.0  # s, widest gap interpolated across for positions and altitude
CHECK_WINDOW_S = 10.0  # s, ADS-B velocity used to check a Comm-B report
GS_TOL_KT = 20.0  # BDS 5,0 groundspeed vs ADS-B
TRACK_TOL_DEG = 20.0  # BDS 5,0 true track vs ADS-B track
TAS_GS_TOL_KT = 200.0  # |TAS - groundspeed| above this: no such wind
HEADING_TOL_DEG = 45.0  # BDS 6,0 heading vs ADS-B track (drift angle)

PER_SECOND = ("groundspeed", "track", "vertical_rate", "tas", "heading_mag", "mach", "sat44")
PER_AIRCRAFT = ("nacp", "nacv", "callsign")
OUT_COLUMNS = ("timestamp", "icao24", "latitude", "longitude", "altitude", "callsign",
               "groundspeed", "track", "vertical_rate", "tas", "heading", "nacp", "nacv",
               "temperature", "temperature_source")

BAD_HEX = "frame not hexadecimal"
BAD_LENGTH = "frame length not 14 or 28 hex digits"
CRC = "CRC failure (DF17/18)"
DUPLICATE = "duplicate frames (same time and frame)"
UNCONFIRMED = "Comm-B address not confirmed by ADS-B"
INCONSISTENT = "Comm-B inconsistent with the aircraft's ADS-B (pyModeS check)"
IMPLAUSIBLE = "BDS 5,0/6,0 implausible against ADS-B velocity"
AMBIGUOUS = "BDS 5,0/6,0 ambiguous"
NO_POSITION = "no position for that aircraft and second"


def decode_frames(frames: pd.DataFrame, path: Path, *, hold_s: float = HOLD_S,
                  max_gap_s: float = MAX_GAP_S,
                  progress: Callable[[int, int], None] | None = None,
                  ) -> tuple[pd.DataFrame, dict[str, int]]:
    """Decode raw frames and merge them to one row per aircraft per second.

    ``frames`` has columns ``timestamp`` (unix s), ``frame`` (hex string, may be bad) and
    ``line`` (1-based line of the file, for messages). Returns the table in the canonical columns
    of :mod:`core.flight` (units: ft, kt, ft/min, deg true) and the dropped frames by reason.
    Raises :class:`FlightDataError` when no frame is valid hex of a Mode-S length, or when the
    frames give no position at all.
    """
    dropped: dict[str, int] = {}
    frames = _valid_frames(frames, path, dropped)
    reports = _decode(frames, dropped, progress)
    _resolve_commb(reports, frames["frame"].to_numpy(), dropped)
    surface_positions(reports)
    if not reports["latitude"].notna().any():
        raise FlightDataError(
            path, f"no aircraft position in {len(frames)} frames: ADS-B position messages "
                  f"(DF17/18 type codes 5-18, 20-22) are needed to place an aircraft, a "
                  f"Comm-B-only recording cannot be used")
    table = _merge_1hz(reports, hold_s, max_gap_s, dropped)
    return table, dropped



PROGRESS_EVERY = 5000  # frames between progress reports


def _valid_frames(frames: pd.DataFrame, path: Path, dropped: dict[str, int]) -> pd.DataFrame:
    if frames.empty:
        raise FlightDataError(path, "no frames", column="frame")
    text = frames["frame"].astype("string").fillna("").str.strip()
    text = text.str.removeprefix("*").str.removesuffix(";").str.upper()  # AVR "*8D...;"
    hex_ok = text.str.fullmatch(r"[0-9A-F]+").fillna(False).to_numpy(bool)
    length_ok = text.str.len().isin((14, 28)).to_numpy(bool)
    good = hex_ok & length_ok
    lines = frames["line"].to_numpy()
    if not good.any():
        first = int(np.argmax(~good))
        why = BAD_HEX if not hex_ok[first] else BAD_LENGTH
        raise FlightDataError(path, f"{why} in every row (e.g. {str(text.iloc[first])[:40]!r})",
                              row=int(lines[first]), column="frame")
    _add(dropped, BAD_HEX, int((~hex_ok).sum()))
    _add(dropped, BAD_LENGTH, int((hex_ok & ~length_ok).sum()))
    out = pd.DataFrame({"timestamp": frames["timestamp"].to_numpy(float)[good],
                        "frame": text.to_numpy(str)[good], "line": lines[good]})
    out = out.sort_values(["timestamp", "frame"], kind="mergesort")
    duplicate = out.duplicated(["timestamp", "frame"])
    _add(dropped, DUPLICATE, int(duplicate.sum()))
    out = out[~duplicate].reset_index(drop=True)
    # DF17/18 with a bad CRC must not reach the stateful decoder: it would pair their CPR.
    from pyModeS.util import crc

    hexes = out["frame"].to_numpy(str)
    extended = np.flatnonzero([h[:2] in _DF17_18 and len(h) == 28 for h in hexes])
    bad_crc = extended[np.array([crc(hexes[i]) != 0 for i in extended], dtype=bool)]
    _add(dropped, CRC, len(bad_crc))
    return out.drop(index=bad_crc).reset_index(drop=True)


# First byte of a DF17 or DF18 frame (DF in its top 5 bits).
_DF17_18 = frozenset(f"{(df << 3) | low:02X}" for df in (17, 18) for low in range(8))


# --- decoding ------------------------------------------------------------------------------


def _decode(frames: pd.DataFrame, dropped: dict[str, int],
            progress: Callable[[int, int], None] | None = None) -> pd.DataFrame:
    """One row per frame: what it says, in canonical units, NaN where it says nothing."""
    from pyModeS import PipeDecoder
    from pyModeS.position import airborne_position_with_ref

    n = len(frames)
    nan = np.full(n, np.nan)
    col = {k: nan.copy() for k in ("latitude", "longitude", "altitude", "groundspeed", "track",
                                   "vertical_rate", "tas", "heading_mag", "nacp", "nacv",
                                   "gs50", "track50", "tas50", "heading60", "mach60", "mach",
                                   "sat44")}
    cpr = np.full((n, 3), -1, dtype=np.int64)  # surface CPR: format, lat, lon
    commb = np.zeros(n, dtype=np.int8)  # 1: BDS 5,0, 2: BDS 6,0, 3: either
    callsign = np.full(n, None, dtype=object)
    icao = np.full(n, "", dtype=object)
    counts = {CRC: 0, UNCONFIRMED: 0, INCONSISTENT: 0}

    pipe = PipeDecoder()
    results = []
    hexes, times = frames["frame"].tolist(), frames["timestamp"].tolist()
    for start in range(0, n, PROGRESS_EVERY):
        chunk = slice(start, start + PROGRESS_EVERY)
        results += [pipe.decode(m, timestamp=t)
                    for m, t in zip(hexes[chunk], times[chunk], strict=True)]
        if progress is not None:
            progress(min(start + PROGRESS_EVERY, n), n)
    pipe.flush()
    for i, r in enumerate(results):
        df = r.get("df")
        icao[i] = str(r.get("icao") or "").lower()
        if df in (17, 18):
            if r.get("crc_valid") is not True:
                counts[CRC] += 1
                continue
            _adsb(r, i, col, cpr, callsign, airborne_position_with_ref)
        elif df in (20, 21):
            if not r.get("icao_verified"):
                counts[UNCONFIRMED] += 1
                continue
            if r.get("altitude_mismatch") or r.get("velocity_mismatch"):
                counts[INCONSISTENT] += 1
                continue
            if df == 20 and r.get("altitude") is not None:
                col["altitude"][i] = r["altitude"]
            _commb(r, i, col, commb, callsign)
            if r.get("bds") is None and not r.get("bds_candidates"):
                col["sat44"][i] = bds44_temperature(hexes[i])
    for why, k in counts.items():
        _add(dropped, why, k)
    out = pd.DataFrame({"timestamp": frames["timestamp"].to_numpy(float), "icao24": icao,
                        **col, "callsign": callsign, "commb": commb,
                        "cpr_format": cpr[:, 0], "cpr_lat": cpr[:, 1], "cpr_lon": cpr[:, 2]})
    return out


def _adsb(r: dict[str, Any], i: int, col: dict[str, np.ndarray], cpr: np.ndarray,
          callsign: np.ndarray, local_cpr: Callable[..., tuple[float, float]]) -> None:
    bds, tc = r.get("bds"), r.get("typecode") or 0
    if bds == "0,5":
        if 9 <= tc <= 18 and r.get("altitude") is not None and not r.get("altitude_mismatch"):
            col["altitude"][i] = r["altitude"]
        if r.get("latitude") is not None and r.get("cpr_lat") is not None:
            # The frame's own CPR bits, decoded locally against the pair's position.
            lat, lon = local_cpr(r["cpr_format"], r["cpr_lat"], r["cpr_lon"],
                                 r["latitude"], r["longitude"])
            col["latitude"][i], col["longitude"][i] = lat, lon
    elif bds == "0,6":
        if r.get("cpr_lat") is not None:
            cpr[i] = (r["cpr_format"], r["cpr_lat"], r["cpr_lon"])
        if r.get("groundspeed") is not None:
            col["groundspeed"][i] = r["groundspeed"]
        if r.get("track") is not None and r.get("track_status") == 1:
            col["track"][i] = r["track"]
    elif bds == "0,9":
        col["nacv"][i] = _num(r.get("nac_v"))
        col["vertical_rate"][i] = _num(r.get("vertical_rate"))
        if r.get("subtype") in (1, 2):
            col["groundspeed"][i] = _num(r.get("groundspeed"))
            col["track"][i] = _num(r.get("track"))
        elif r.get("airspeed_type") == "TAS":
            col["tas"][i] = _num(r.get("airspeed"))
    elif bds in ("6,2", "6,5"):
        col["nacp"][i] = _num(r.get("nac_p"))
    elif bds == "0,8":
        callsign[i] = _callsign(r.get("callsign"))


def _commb(r: dict[str, Any], i: int, col: dict[str, np.ndarray], commb: np.ndarray,
           callsign: np.ndarray) -> None:
    bds = r.get("bds")
    candidates = set(r.get("bds_candidates") or ([bds] if bds else []))
    if bds == "2,0":
        callsign[i] = _callsign(r.get("callsign"))
    if {"5,0", "6,0"} <= candidates:
        commb[i] = 3
    elif bds == "5,0":
        commb[i] = 1
        col["gs50"][i] = _num(r.get("groundspeed"))
        col["track50"][i] = _num(r.get("true_track"))
        col["tas50"][i] = _num(r.get("true_airspeed"))
    elif bds == "6,0":
        commb[i] = 2
        col["heading60"][i] = _num(r.get("magnetic_heading"))
        col["mach60"][i] = _num(r.get("mach"))


def _num(value: object) -> float:
    return np.nan if value is None else float(value)  # type: ignore[arg-type]


def _callsign(value: object) -> str | None:
    text = str(value or "").replace("_", " ").replace("#", " ").strip()
    return text or None


# --- Comm-B plausibility -------------------------------------------------------------------


def _resolve_commb(reports: pd.DataFrame, hexes: np.ndarray, dropped: dict[str, int]) -> None:
    """Check BDS 5,0 / 6,0 readings against ADS-B velocity; keep the plausible ones (in place)."""
    kind = reports["commb"].to_numpy()
    rows = np.flatnonzero(kind > 0)
    if rows.size == 0:
        return
    # Ambiguous frames: read the payload both ways.
    for i in rows[kind[rows] == 3]:
        from pyModeS.decoder.bds import bds50, bds60

        payload = int(hexes[i][8:22], 16)
        r50, r60 = bds50.decode_bds50(payload), bds60.decode_bds60(payload)
        reports.loc[i, ["gs50", "track50", "tas50", "heading60", "mach60"]] = [
            _num(r50.get("groundspeed")), _num(r50.get("true_track")),
            _num(r50.get("true_airspeed")), _num(r60.get("magnetic_heading")),
            _num(r60.get("mach"))]
    ref = _nearest_adsb_velocity(reports, rows)
    gs_ref, trk_ref = ref["groundspeed"].to_numpy(), ref["track"].to_numpy()
    has_ref = np.isfinite(gs_ref) & np.isfinite(trk_ref)
    sub = reports.loc[rows]
    gs50, trk50, tas50 = (sub[c].to_numpy() for c in ("gs50", "track50", "tas50"))
    hdg60 = sub["heading60"].to_numpy()
    with np.errstate(invalid="ignore"):
        ok50 = (has_ref & np.isfinite(tas50)
                & ~(np.abs(gs50 - gs_ref) > GS_TOL_KT)  # NaN (not reported) passes
                & ~(angle_diff_deg(trk50, trk_ref) > TRACK_TOL_DEG)
                & (np.abs(tas50 - gs_ref) <= TAS_GS_TOL_KT))
        ok60 = has_ref & (angle_diff_deg(hdg60, trk_ref) <= HEADING_TOL_DEG)
    k = kind[rows]
    use50 = ((k == 1) & (ok50 | ~has_ref)) | ((k == 3) & ok50 & ~ok60)
    use60 = ((k == 2) & (ok60 | ~has_ref)) | ((k == 3) & ok60 & ~ok50)
    _add(dropped, IMPLAUSIBLE, int((((k == 1) | (k == 2)) & ~use50 & ~use60).sum()))
    _add(dropped, AMBIGUOUS, int(((k == 3) & ~use50 & ~use60).sum()))
    tas = reports["tas"].to_numpy().copy()
    heading = reports["heading_mag"].to_numpy().copy()
    tas[rows[use50]] = tas50[use50]
    heading[rows[use60]] = hdg60[use60]
    mach = reports["mach"].to_numpy().copy()
    mach[rows[use60]] = sub["mach60"].to_numpy()[use60]
    reports["tas"], reports["heading_mag"], reports["mach"] = tas, heading, mach


def _nearest_adsb_velocity(reports: pd.DataFrame, rows: np.ndarray) -> pd.DataFrame:
    """ADS-B groundspeed and track nearest in time (within CHECK_WINDOW_S) to the given rows."""
    vel = reports[reports["groundspeed"].notna() & reports["track"].notna()]
    left = reports.loc[rows, ["timestamp", "icao24"]].reset_index(names="row")
    merged = pd.merge_asof(left, vel[["timestamp", "icao24", "groundspeed", "track"]],
                           on="timestamp", by="icao24", direction="nearest",
                           tolerance=CHECK_WINDOW_S)
    return merged.sort_values("row")


# --- 1 Hz merge ----------------------------------------------------------------------------


def _merge_1hz(reports: pd.DataFrame, hold_s: float, max_gap_s: float,
               dropped: dict[str, int]) -> pd.DataFrame:
    used = reports[["latitude", "altitude", *PER_SECOND, *PER_AIRCRAFT]].notna().any(axis=1)
    reports = reports[used & (reports["icao24"] != "")]
    grids = [g for _, rep in reports.groupby("icao24", sort=True)
             if (g := aircraft_grid(rep, max_gap_s)) is not None]
    if not grids:
        _add(dropped, NO_POSITION, len(reports))
        return pd.DataFrame({c: pd.Series(dtype=float) for c in OUT_COLUMNS})
    table = pd.concat(grids, ignore_index=True).sort_values(["timestamp", "icao24"],
                                                             kind="mergesort")
    table = table.reset_index(drop=True)
    for column in PER_SECOND:  # last valid report in [t - hold_s, t]
        table[column] = _asof(table, reports, column, tolerance=hold_s)
    for column in PER_AIRCRAFT:  # last known, else first known, value of the aircraft
        last = _asof(table, reports, column, tolerance=None)
        first = _asof(table, reports, column, tolerance=None, direction="forward")
        table[column] = last.where(last.notna(), first)
    table["heading"] = _true_heading(table.pop("heading_mag").to_numpy(), table)
    add_temperature(table, _asof(table, reports, "mach", tolerance=SAME_SECOND_S),
                    _asof(table, reports, "tas", tolerance=SAME_SECOND_S))
    table["callsign"] = table["callsign"].astype("string")
    _count_unplaced(reports, table, dropped)
    return table[list(OUT_COLUMNS)]


def _true_heading(heading_mag_deg: np.ndarray, table: pd.DataFrame) -> np.ndarray:
    """TRUE heading (deg, [0, 360)): magnetic + WMM declination at the row's position and date."""
    out = np.full(heading_mag_deg.shape, np.nan)
    has = np.isfinite(heading_mag_deg)
    if has.any():
        declination = declination_deg(table["latitude"].to_numpy()[has],
                                      table["longitude"].to_numpy()[has],
                                      table["timestamp"].to_numpy()[has])
        out[has] = np.mod(heading_mag_deg[has] + declination, 360.0)
    return out


def _asof(table: pd.DataFrame, reports: pd.DataFrame, column: str, *,
          tolerance: float | None, direction: str = "backward") -> pd.Series:
    right = reports.loc[reports[column].notna(), ["timestamp", "icao24", column]]
    merged = pd.merge_asof(table[["timestamp", "icao24"]], right, on="timestamp", by="icao24",
                           direction=direction, tolerance=tolerance, allow_exact_matches=True)
    return merged[column]


def _count_unplaced(reports: pd.DataFrame, table: pd.DataFrame, dropped: dict[str, int]) -> None:
    """Frames whose (aircraft, second) has no row, or whose aircraft has no row at all."""
    second = np.ceil(reports["timestamp"].to_numpy())  # a report belongs to the row at or after it
    emitted = pd.MultiIndex.from_arrays([table["icao24"], table["timestamp"]])
    placed = pd.MultiIndex.from_arrays([reports["icao24"], second]).isin(emitted)
    per_aircraft = ~reports[["latitude", "altitude", *PER_SECOND]].notna().any(axis=1)
    placed |= per_aircraft.to_numpy() & reports["icao24"].isin(set(table["icao24"])).to_numpy()
    _add(dropped, NO_POSITION, int((~placed).sum()))
