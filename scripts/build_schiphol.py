"""Build ``sample_flights/schiphol_20170111_1200-1300UTC.csv.gz`` from the shared Schiphol hour.

Source: ``meteo-particle_aggregated_20170111_12-13UTC.csv.gz`` (github junzis/meteo-particle-model
@c3dc875 ``data/aggregated.csv``, GPL-3.0): merged ADS-B + Mode-S EHS rows of 296 aircraft.

What is done to it, and nothing else:
* columns renamed to the project schema (ADS-B ``gs_adsb``/``trk_adsb`` are the ground vector);
* BDS 6,0 heading is magnetic: declination from the World Magnetic Model is added (about +1.1°);
* BDS 5,0 TAS is sparse (one row in two): each row gets the aircraft's TAS report nearest in time
  within 2 s, so that ground and air vector meet in one row (wind = ground − air, paper Fig. 1);
* no wind column is written: the core derives the winds, and its gross-error limits and outlier
  rejection meet the source's spikes of hundreds of m/s.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from core import declination_deg

SOURCE = Path("../shared/data/meteo-particle_aggregated_20170111_12-13UTC.csv.gz")
OUT = Path("sample_flights/schiphol_20170111_1200-1300UTC.csv.gz")


def build_schiphol(source: Path = SOURCE, out: Path = OUT) -> Path:
    raw = pd.read_csv(source)
    raw["icao"] = raw["icao"].str.lower()
    raw = raw.sort_values(["ts", "icao"], kind="mergesort")
    tas = raw.loc[raw["tas"].notna(), ["ts", "icao", "tas"]].rename(columns={"tas": "tas_near"})
    merged = pd.merge_asof(raw, tas, on="ts", by="icao", direction="nearest", tolerance=2.0)
    heading = (merged["hdg"] + declination_deg(merged["lat"], merged["lon"], merged["ts"])) % 360
    table = pd.DataFrame({
        "timestamp": merged["ts"].round(1),
        "icao24": merged["icao"],
        "latitude": merged["lat"].round(5),
        "longitude": merged["lon"].round(5),
        "altitude": merged["alt"],
        "groundspeed": merged["gs_adsb"],
        "track": merged["trk_adsb"],
        "tas": merged["tas_near"],
        "heading": heading.round(2),
    })
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, compression={"method": "gzip", "mtime": 0})
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", type=Path, default=SOURCE)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    print(build_schiphol(args.source, args.out))
