"""Build ``sample_flights/climb_fuelflow_a320.csv``: a recorded A320 climb with its weight.

Source: ``traffic/data/samples/performance/fuelflow_a320.json.gz`` of the PyPI wheel
traffic 2.13 (MIT licence, (c) Xavier Olive and the traffic contributors), an A320 flight of
2011-07-23 recorded on board at 1 Hz: altitude (ft), groundspeed (kt), track (deg), CAS (kt),
drift (deg), weight (kg), fuel flow, attitudes. traffic is not a dependency: give the path of
the file taken from the wheel (a zip) with ``--source``.

The recording has no position, no vertical rate, no airspeed vector and no aircraft address,
so the conversion derives them (documented, all in the project CSV schema):

- latitude/longitude: dead-reckoned from groundspeed and track (trapezoidal rule, WGS-84 ENU
  of ``core.geo``) from an arbitrary origin, ORIGIN; the positions are therefore exactly
  consistent with the ground velocity and carry no independent information;
- vertical_rate (ft/min): centred difference of the altitude;
- tas (kt): from CAS and altitude, ISA, by openap's ``aero.cas2tas`` (no temperature recorded);
- heading (deg true): track − drift (drift = track − heading; the sign that keeps the derived
  wind steady through the turns, checked by ``--check-drift``);
- icao24 ``a320ff`` and callsign ``FUELFLOW`` are labels, typecode A320; no NACp/NACv;
- ``mass``: the recorded weight (kg), the truth the filter is judged against.

Kept: lift-off (first row) to 120 s after top of climb.

    .venv/bin/python -m scripts.build_fuelflow_a320 --source fuelflow_a320.json.gz
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from core import from_enu
from core.units import FT, KT

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "sample_flights" / "climb_fuelflow_a320.csv"
ORIGIN = (45.0, 1.0)  # arbitrary: the recording has no position
MARGIN_S = 120


def tas_from_cas_kt(cas_kt: np.ndarray, alt_ft: np.ndarray) -> np.ndarray:
    from openap import aero

    return np.asarray(aero.cas2tas(cas_kt * KT, alt_ft * FT)) / KT


def wind_from(df: pd.DataFrame, heading_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """East/north wind (m/s) as ground − air vector."""
    trk, hdg = np.radians(df["track"].to_numpy()), np.radians(heading_deg)
    gs, tas = df["groundspeed"].to_numpy() * KT, df["tas"].to_numpy() * KT
    return gs * np.sin(trk) - tas * np.sin(hdg), gs * np.cos(trk) - tas * np.cos(hdg)


def convert(raw: pd.DataFrame, drift_sign: float = -1.0) -> pd.DataFrame:
    raw = raw.sort_values("timestamp").reset_index(drop=True)
    t = ((pd.to_datetime(raw["timestamp"], utc=True) - pd.Timestamp(0, tz="UTC"))
         / pd.Timedelta(seconds=1)).to_numpy(dtype=float)
    alt = raw["altitude"].to_numpy(dtype=float)
    top = int(np.flatnonzero(alt >= alt.max() - 100.0)[0])
    keep = slice(0, min(len(raw), top + MARGIN_S + 1))
    raw, t, alt = raw.iloc[keep].reset_index(drop=True), t[keep], alt[keep]
    track = raw["track"].to_numpy(dtype=float) % 360.0
    gs_ms = raw["groundspeed"].to_numpy(dtype=float) * KT
    ve, vn = gs_ms * np.sin(np.radians(track)), gs_ms * np.cos(np.radians(track))
    dt = np.diff(t, prepend=t[0])
    east = np.cumsum(0.5 * (ve + np.roll(ve, 1)) * dt * (dt > 0))
    north = np.cumsum(0.5 * (vn + np.roll(vn, 1)) * dt * (dt > 0))
    lat, lon, _ = from_enu(east, north, alt * FT, *ORIGIN)
    vs = np.gradient(alt, t) * 60.0  # ft/min
    out = pd.DataFrame({
        "timestamp": np.round(t).astype(np.int64), "icao24": "a320ff",
        "latitude": np.round(lat, 6), "longitude": np.round(lon, 6),
        "altitude": np.round(alt).astype(np.int64), "callsign": "FUELFLOW", "typecode": "A320",
        "groundspeed": np.round(raw["groundspeed"].to_numpy(dtype=float), 1),
        "track": np.round(track, 2), "vertical_rate": np.round(vs).astype(np.int64),
        "tas": np.round(tas_from_cas_kt(raw["CAS"].to_numpy(dtype=float), alt), 1),
    })
    out["heading"] = np.round((track + drift_sign * raw["drift"].to_numpy(dtype=float)) % 360, 2)
    out["mass"] = np.round(raw["weight"].to_numpy(dtype=float), 1)
    return out


def drift_check(raw: pd.DataFrame) -> None:
    """Wind steadiness (std of the wind's east/north over 60-s windows) for both drift signs."""
    for sign in (-1.0, 1.0):
        df = convert(raw, sign)
        wx, wy = wind_from(df, df["heading"].to_numpy())
        w = pd.DataFrame({"wx": wx, "wy": wy})
        jitter = float(w.rolling(60).std().mean().mean())
        print(f"heading = track {'−' if sign < 0 else '+'} drift: mean 60-s wind std "
              f"{jitter:.2f} m/s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", type=Path, required=True,
                    help="fuelflow_a320.json.gz taken from the traffic 2.13 wheel")
    ap.add_argument("--check-drift", action="store_true")
    args = ap.parse_args()
    raw = pd.read_json(args.source, compression="gzip")
    if args.check_drift:
        drift_check(raw)
        return
    out = convert(raw)
    out.to_csv(OUT, index=False)
    print(f"{OUT.name}: {len(out)} rows, mass {out['mass'].iloc[0]:.0f} -> "
          f"{out['mass'].iloc[-1]:.0f} kg")


if __name__ == "__main__":
    main()
