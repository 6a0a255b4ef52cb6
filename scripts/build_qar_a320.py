"""Build ``sample_flights/climb_qar_a320.csv``: a second recorded A320 climb with its mass.

Source: ``examples/data/flight_a320_qar.csv`` of github junzis/openap (LGPL-3.0, (c) Junzi
Sun and the openap contributors), an A320 flight of 2023-03-29 from a quick access recorder
at 1 Hz: pressure altitude ALTI_STD_FT (ft), GRND_SPD_KT, VERT_SPD_FTMN, TRUE_AIR_SPD_KT,
MASS_KG, FUEL_FLOW_KGH. Give its path with ``--source``.

The recording has no position, no track and no heading, so the conversion derives them
(documented, all in the project CSV schema):

- track and heading: 0° (north) throughout, the recording's own course being unknown;
  latitude/longitude are dead-reckoned from the groundspeed along that track from an
  arbitrary origin, ORIGIN. The ground and air vectors are therefore along one line: the
  wind derived as ground − air is the along-track (head/tail) component only, the crosswind
  is lost. A climb in a turn looks straight here;
- ``tas`` is the recorded true airspeed, ``vertical_rate`` the recorded one; no temperature
  (not in the recording), no NACp/NACv; icao24 ``a320aa``, callsign ``QAR320`` are labels;
- ``mass``: the recorded mass (kg), the truth the filter is judged against.

Kept: lift-off (the first row 100 ft above the runway with groundspeed above 100 kt) to
120 s after the top of climb.

    .venv/bin/python -m scripts.build_qar_a320 --source flight_a320_qar.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from core.geo import from_enu
from core.units import FT, KT

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "sample_flights" / "climb_qar_a320.csv"
ORIGIN = (48.0, 2.0)  # arbitrary: the recording has no position
MARGIN_S = 120


def convert(raw: pd.DataFrame) -> pd.DataFrame:
    t = ((pd.to_datetime(raw["PLOT_DATE"], utc=True) - pd.Timestamp(0, tz="UTC"))
         / pd.Timedelta(seconds=1)).to_numpy(dtype=float)
    alt = raw["ALTI_STD_FT"].to_numpy(dtype=float)
    gs = raw["GRND_SPD_KT"].to_numpy(dtype=float)
    runway = float(np.median(alt[gs < 30.0]))
    lift = int(np.flatnonzero((alt > runway + 100.0) & (gs > 100.0))[0])
    top = int(np.flatnonzero(alt >= alt.max() - 100.0)[0])
    keep = slice(lift, min(len(raw), top + MARGIN_S + 1))
    raw, t, alt, gs = raw.iloc[keep].reset_index(drop=True), t[keep], alt[keep], gs[keep]
    dt = np.diff(t, prepend=t[0])
    north = np.cumsum(0.5 * (gs + np.roll(gs, 1)) * KT * dt * (dt > 0))
    lat, lon, _ = from_enu(np.zeros_like(north), north, alt * FT, *ORIGIN)
    return pd.DataFrame({
        "timestamp": np.round(t).astype(np.int64), "icao24": "a320aa",
        "latitude": np.round(lat, 6), "longitude": np.round(lon, 6),
        "altitude": np.round(alt).astype(np.int64), "callsign": "QAR320", "typecode": "A320",
        "groundspeed": np.round(gs, 1), "track": 0.0,
        "vertical_rate": np.round(raw["VERT_SPD_FTMN"].to_numpy(dtype=float)).astype(np.int64),
        "tas": np.round(raw["TRUE_AIR_SPD_KT"].to_numpy(dtype=float), 1), "heading": 0.0,
        "mass": np.round(raw["MASS_KG"].to_numpy(dtype=float), 1),
    })


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", type=Path, required=True,
                    help="examples/data/flight_a320_qar.csv of github junzis/openap")
    args = ap.parse_args()
    out = convert(pd.read_csv(args.source))
    out.to_csv(OUT, index=False)
    print(f"{OUT.name}: {len(out)} rows, {out['altitude'].iloc[0]} -> {out['altitude'].max()} "
          f"ft, mass {out['mass'].iloc[0]:.0f} -> {out['mass'].iloc[-1]:.0f} kg")


if __name__ == "__main__":
    main()
