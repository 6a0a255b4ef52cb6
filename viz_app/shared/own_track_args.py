"""The options ``--own ICAO24`` and ``--ground LAT,LON`` of the wind command and of the server,
read into the wind filter's own track."""

from __future__ import annotations

import argparse
import math

from core import Flight, ParameterError
from core.wind import OwnTrack, airborne, ground_station


def float_list(text: str, n: int, option: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise ParameterError(f"{option} {text}: expected {n} comma-separated numbers")
    return values


def own_track_from_args(args: argparse.Namespace, flight: Flight) -> OwnTrack:
    if getattr(args, "own", None):
        return airborne(flight, args.own)
    if getattr(args, "ground", None):
        lat, lon = float_list(args.ground, 2, "--ground")
        return ground_station(flight, lat, lon)
    return ground_station(flight)
