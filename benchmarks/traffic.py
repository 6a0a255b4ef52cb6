"""Many hours of terminal-area traffic in one file, for the large-input benchmarks and tests.

Simulated hours of ``core.scenario_tma`` (different seeds) end to end, ``per_hour`` aircraft
each, renamed so that every aircraft is its own. ``rough=True`` makes the file harder, as real
files are: some aircraft without vertical rate (the segment rule differentiates the altitude),
some flying south (their track crosses ±180°), reports missing in stretches longer than the
interpolation allows, repeated timestamps, fractional times and a few one-report aircraft.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from core.scenario_tma import simulate_tma


def traffic_frame(hours: int, per_hour: int = 24, seed: int = 0, rough: bool = False
                  ) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    parts, made = [], 0
    for h in range(hours):
        hour = []
        for sub in range(-(-per_hour // 14)):  # a scenario hour holds 14 aircraft
            frame, _ = simulate_tma(seed=seed * 1000 + 2 * h + sub)
            frame["timestamp"] += 3600.0 * h
            hour.append(frame)
        frame = pd.concat(hour, ignore_index=True)
        keep = pd.unique(frame["icao24"])[:per_hour]
        frame = frame[frame["icao24"].isin(keep)].copy()
        names = {old: f"{0x400000 + made + k:06x}" for k, old in enumerate(keep)}
        made += len(keep)
        frame["icao24"] = frame["icao24"].map(names)
        parts.append(frame)
    out = pd.concat(parts, ignore_index=True)
    if rough:
        out = _roughen(out, rng)
    return out.sort_values(["timestamp", "icao24"], kind="mergesort").reset_index(drop=True)


def _roughen(frame: pd.DataFrame, rng: np.random.Generator) -> pd.DataFrame:
    frame = frame.copy()
    names = pd.unique(frame["icao24"])
    pick = lambda share: set(rng.choice(names, max(1, int(share * len(names))),  # noqa: E731
                                        replace=False))
    no_vr, south = pick(0.25), pick(0.25)
    frame.loc[frame["icao24"].isin(no_vr), "vertical_rate"] = np.nan
    turn = frame["icao24"].isin(south)
    frame.loc[turn, "track"] = (frame.loc[turn, "track"] + 90.0) % 360.0
    for col in ("groundspeed", "track", "vertical_rate"):
        gone = rng.random(len(frame)) < 0.01  # single reports missing
        frame.loc[gone, col] = np.nan
    holes = rng.choice(len(frame), 20, replace=False)  # stretches missing: gaps over 3 s
    for i in holes:
        frame.loc[frame.index[i:i + 40], "groundspeed"] = np.nan
    frame["timestamp"] = frame["timestamp"] + np.round(rng.uniform(0.0, 0.9, len(frame)), 1) \
        * (rng.random(len(frame)) < 0.3)
    dup = frame.sample(n=min(200, len(frame)), random_state=int(rng.integers(1 << 31)))
    dup = dup.assign(altitude=dup["altitude"] + 100.0)  # same time, other values: first counts
    lone = frame.iloc[rng.choice(len(frame), 3, replace=False)].copy()
    lone["icao24"] = [f"{0x4f0000 + k:06x}" for k in range(len(lone))]
    return pd.concat([frame, dup, lone], ignore_index=True)


def write_traffic(path: str | Path, hours: int, per_hour: int = 24, seed: int = 0,
                  rough: bool = False) -> Path:
    path = Path(path)
    traffic_frame(hours, per_hour, seed, rough).to_csv(path, index=False, float_format="%.10g")
    return path
