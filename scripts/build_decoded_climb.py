"""Build the decoded climbs ``sample_flights/climb_BAW3AK_LFBO.csv`` and ``climb_AFR34ZG_LFPG.csv``.

Sources (raw Mode-S frames, MIT licence, see ``../shared/data/README.md``):
* ``traffic_docs_tutorial_BAW3AK_400f99_LFBO.jsonl.gz``: github xoolive/traffic @8286f88
  ``docs/tutorial.jsonl.gz``, BAW3AK (400f99) Toulouse -> London, 2024-06-06;
* ``traffic_rs1090_full_flight_short_AFR34ZG_393322.jsonl.gz``: PyPI traffic 2.13
  ``traffic/data/samples/rs1090/full_flight_short.jsonl``, AFR34ZG (393322) Paris CDG ->
  Toulouse, 2024-07-06.

The frames are decoded by :func:`core.flight.load_flight` (pyModeS 3 through
:func:`core.adsb.decode_frames`: 1 Hz, TRUE heading). Kept: one aircraft from ``margin_s``
before lift-off (the take-off roll) to ``margin_s`` after top of climb, or the whole flight.
Lift-off is the first second 100 ft above the first (on-ground) altitude; top of climb the
first second within 100 ft of the flight's highest altitude. Written in the project CSV schema
(unix seconds, ft, kt, ft/min, deg true).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np
import pandas as pd

from core import load_flight

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data"
BAW3AK = DATA / "traffic_docs_tutorial_BAW3AK_400f99_LFBO.jsonl.gz"
AFR34ZG = DATA / "traffic_rs1090_full_flight_short_AFR34ZG_393322.jsonl.gz"
OUT_DIR = ROOT / "sample_flights"
COLUMNS = {  # column -> decimals kept (None: as is)
    "timestamp": 0, "icao24": None, "latitude": 6, "longitude": 6, "altitude": 0,
    "callsign": None, "groundspeed": 1, "track": 2, "vertical_rate": 0, "tas": 0,
    "heading": 2, "nacp": 0, "nacv": 0,
}
INTEGER = ("timestamp", "altitude", "vertical_rate", "tas", "nacp", "nacv")

ATTRIBUTION = {
    "climb_BAW3AK_LFBO.csv": (
        "BAW3AK (400f99), Toulouse LFBO -> London, 2024-06-06",
        "github [xoolive/traffic](https://github.com/xoolive/traffic) @8286f88 "
        "`docs/tutorial.jsonl.gz` (shared copy `traffic_docs_tutorial_BAW3AK_400f99_LFBO"
        ".jsonl.gz`), MIT licence, (c) Xavier Olive and the traffic contributors"),
    "climb_AFR34ZG_LFPG.csv": (
        "AFR34ZG (393322), Paris LFPG -> Toulouse, 2024-07-06",
        "PyPI [traffic](https://pypi.org/project/traffic/) 2.13 "
        "`traffic/data/samples/rs1090/full_flight_short.jsonl` (shared copy "
        "`traffic_rs1090_full_flight_short_AFR34ZG_393322.jsonl.gz`), MIT licence, "
        "(c) Xavier Olive and the traffic contributors"),
}


def climb_segment(track: pd.DataFrame, margin_s: float = 120.0) -> pd.DataFrame:
    """Rows from margin_s before lift-off to margin_s after top of climb (see module doc)."""
    alt = track["altitude"].to_numpy()
    t = track["timestamp"].to_numpy()
    airborne = np.flatnonzero(alt > alt[0] + 100.0)
    lift_off = t[airborne[0]] if airborne.size else t[0]
    top = t[np.flatnonzero((alt >= alt.max() - 100.0) & (t >= lift_off))[0]]
    return track[(t >= lift_off - margin_s) & (t <= top + margin_s)]


def build_decoded_climb(out_dir: Path = OUT_DIR, source: Path = BAW3AK, *,
                        icao24: str = "400f99", name: str = "climb_BAW3AK_LFBO.csv",
                        whole_flight: bool = False, margin_s: float = 120.0) -> Path:
    """Decode ``source``, keep ``icao24``'s climb (or whole flight), write ``out_dir/name``."""
    flight = load_flight(source)
    track = flight.track(icao24).reset_index(drop=True)
    if track.empty:
        raise ValueError(f"{source}: aircraft {icao24} not decoded")
    if not whole_flight:
        track = climb_segment(track, margin_s)
    table = pd.DataFrame({c: track[c] for c in COLUMNS})
    for column, decimals in COLUMNS.items():
        if decimals is not None:
            table[column] = table[column].round(decimals)
        if column in INTEGER:
            table[column] = table[column].astype("Int64")
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / name
    table.to_csv(out, index=False)
    _write_attribution(out_dir, name, len(table))
    return out


def _write_attribution(out_dir: Path, name: str, rows: int) -> None:
    """Replace this file's section of ATTRIBUTION.md, leaving the others as they are."""
    what, origin = ATTRIBUTION.get(name, (name, "see scripts/build_decoded_climb.py"))
    start, end = f"<!-- {name}: start -->", f"<!-- {name}: end -->"
    section = "\n".join([
        start,
        f"## `{name}`",
        "",
        f"{what}: {rows} rows, one per second, decoded from raw Mode-S frames.",
        "",
        f"- Origin: {origin}.",
        "- Decoded with [pyModeS](https://github.com/junzis/pyModeS) 3 (GPL-3.0) by "
        "`core/adsb.py`: CPR positions, ADS-B velocity with NACv, NACp (TC 29/31), Comm-B "
        "BDS 5,0 TAS and BDS 6,0 heading, the magnetic heading turned TRUE with the World "
        "Magnetic Model (pygeomag); merged to 1 Hz.",
        "- Built by `scripts/build_decoded_climb.py`; licence of the derived file: MIT "
        "(source) inside this GPL-3.0-or-later project.",
        end,
    ])
    path = out_dir / "ATTRIBUTION.md"
    text = path.read_text() if path.exists() else "# Sample flights: origin and licences\n"
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.S)
    if pattern.search(text):
        text = pattern.sub(lambda _: section, text)
    else:
        text = text.rstrip("\n") + "\n\n" + section + "\n"
    path.write_text(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=OUT_DIR)
    parser.add_argument("--whole-flight", action="store_true")
    args = parser.parse_args()
    for source, icao24, name in ((BAW3AK, "400f99", "climb_BAW3AK_LFBO.csv"),
                                 (AFR34ZG, "393322", "climb_AFR34ZG_LFPG.csv")):
        out = build_decoded_climb(args.out_dir, source, icao24=icao24, name=name,
                                  whole_flight=args.whole_flight)
        print(out)


if __name__ == "__main__":
    main()
