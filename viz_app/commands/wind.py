"""Command-line glue of the wind filter for ``viz-app estimate``."""

from __future__ import annotations

import argparse
import math

import numpy as np

from core import LIMITS, Flight, ParameterError, check_bins
from core.wind import (
    VARIANTS,
    OwnTrack,
    WindEstimate,
    WindSettings,
    airborne,
    estimate_wind,
    ground_station,
    truth_beside,
)


def add_wind_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("wind-profile Kalman filter (in 't Veld et al.)")
    own = g.add_mutually_exclusive_group()
    own.add_argument("--ground", metavar="LAT,LON",
                     help="ground-station mode: the own track is this point (default: the "
                          "reference point the file implies)")
    own.add_argument("--own", metavar="ICAO24",
                     help="airborne mode: this aircraft's track is the own track")
    d = WindSettings()
    g.add_argument("--alpha", type=LIMITS["alpha"], default=d.alpha,
                   help="α, (m/s)² added to R per NM from the own track, eq. 10 "
                        "(default %(default)s)")
    g.add_argument("--q", type=LIMITS["q"], default=d.q,
                   help="Q, (m/s)² added to P per second, eq. 12 (default %(default)s)")
    g.add_argument("--r-alt", type=LIMITS["r_alt"], default=d.r_alt,
                   help="R_alt, (m/s)² of a report on the own track, eq. 10 (default %(default)s)")
    g.add_argument("--bin-ft", type=LIMITS["bin_ft"], default=d.bin_ft,
                   help="altitude bin width (ft)")
    g.add_argument("--top-ft", type=LIMITS["top_ft"], default=d.top_ft,
                   help="top of the profile (ft)")
    g.add_argument("--max-distance-nm", type=LIMITS["max_distance_nm"], default=d.max_distance_nm,
                   help="reports farther from the own track are not used (default %(default)s)")
    g.add_argument("--variant", choices=VARIANTS, default=d.variant,
                   help="filter speed and direction (the paper) or east/north components")
    g.add_argument("--nominal", metavar="V0_MS,H0_FT,DIR_DEG",
                   help="start the power law (eq. 1) from this nominal wind instead of the "
                        "first observation")
    g.add_argument("--profile-every", type=LIMITS["profile_every"], default=60.0, metavar="SECONDS",
                   help="JSON: one profile row every SECONDS from the first observation")


def _floats(text: str, n: int, option: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise ParameterError(f"{option} {text}: expected {n} comma-separated numbers")
    return values


def settings_from_args(args: argparse.Namespace) -> WindSettings:
    nominal = None
    if args.nominal:
        v0, h0, d0 = _floats(args.nominal, 3, "--nominal")
        nominal = (LIMITS["nominal_V0"].check(v0, "--nominal V0"),
                   LIMITS["nominal_h0"].check(h0, "--nominal h0"),
                   LIMITS["nominal_direction"].check(d0, "--nominal direction"))
    for option in ("alpha", "q", "r_alt", "bin_ft", "top_ft", "max_distance_nm",
                   "profile_every"):  # also when args come from elsewhere than the parser
        LIMITS[option].check(getattr(args, option))
    check_bins(args.bin_ft, args.top_ft)
    try:
        settings = WindSettings(bin_ft=args.bin_ft, top_ft=args.top_ft, r_alt=args.r_alt,
                                alpha=args.alpha, q=args.q, variant=args.variant,
                                max_distance_nm=args.max_distance_nm, nominal=nominal)
        _ = settings.speed_params, settings.direction_params  # α, Q, R_alt >= 0
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    return settings


def own_track_from_args(args: argparse.Namespace, flight: Flight) -> OwnTrack:
    if getattr(args, "own", None):
        return airborne(flight, args.own)
    if getattr(args, "ground", None):
        lat, lon = _floats(args.ground, 2, "--ground")
        return ground_station(flight, lat, lon)
    return ground_station(flight)


def run_wind(args: argparse.Namespace, flight: Flight) -> tuple[WindEstimate | None, list[str]]:
    """The wind estimate, or None with the reason when the file has no usable winds."""
    settings = settings_from_args(args)
    own = own_track_from_args(args, flight)
    try:
        est = estimate_wind(flight, settings, own)
    except ValueError as exc:
        return None, [f"wind: not estimated: {exc}"]
    lines = est.summary_lines()
    truth = truth_beside(flight.path)
    if truth is not None:
        k = est.n_steps - 1
        p = est.at_seconds([k])
        err = truth.vector_error(est.t0 + k, est.bins.altitude_ft, p.u_ms[0], p.v_ms[0])
        n_obs = np.bincount(est.bins.weights(est.observations.alt_ft)[0], minlength=est.bins.n)
        dense = n_obs >= 100
        if dense.any():
            lines.append(f"  against the truth beside the file: median vector error "
                         f"{np.median(err[dense]):.1f} m/s at the {int(dense.sum())} bins with "
                         f"100+ reports, {np.median(err):.1f} m/s at all bins")
    return est, lines
