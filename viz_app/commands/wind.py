"""Command-line glue of the wind filter for ``viz-app estimate``."""

from __future__ import annotations

import argparse
import math

import numpy as np

from core import LIMITS, Flight, ParameterError, ProgressBar, check_bins
from core.wind import (
    FIT_EVALUATIONS,
    NOISE_DEFAULTS,
    NOISE_FIELDS,
    OBJECTIVES,
    VARIANTS,
    HoldoutScore,
    OwnTrack,
    TuneData,
    TuneResult,
    WindEstimate,
    WindObservations,
    WindSettings,
    checked_tuning,
    defaults_for,
    estimate_wind,
    score,
    setting_words,
    truth_beside,
    wind_observations,
    with_kind_defaults,
)
from viz_app.shared.own_track_args import float_list, own_track_from_args


def _by_kind(name: str) -> str:
    """The option's default for each kind of report, for its help."""
    return ", ".join(f"{getattr(k, name):g} for {k.label}" for k in NOISE_DEFAULTS.values())


def add_wind_arguments(parser: argparse.ArgumentParser, own_track: bool = True) -> None:
    g = parser.add_argument_group("wind-profile Kalman filter (in 't Veld et al.)")
    if own_track:
        own = g.add_mutually_exclusive_group()
        own.add_argument("--ground", metavar="LAT,LON",
                         help="ground-station mode: the own track is this point (default: the "
                              "reference point the file implies)")
        own.add_argument("--own", metavar="ICAO24",
                         help="airborne mode: this aircraft's track is the own track")
    d = WindSettings()
    g.add_argument("--alpha", type=LIMITS["alpha"], default=None,
                   help="α, (m/s)² added to R per NM from the own track, eq. 10 (default "
                        + _by_kind("alpha") + ")")
    g.add_argument("--q", type=LIMITS["q"], default=None,
                   help="Q, (m/s)² added to P per second, eq. 12 (default " + _by_kind("q") + ")")
    g.add_argument("--r-alt", type=LIMITS["r_alt"], default=None,
                   help="R_alt, (m/s)² of a report on the own track, eq. 10 (default "
                        + _by_kind("r_alt") + ")")
    g.add_argument("--bin-ft", type=LIMITS["bin_ft"], default=d.bin_ft,
                   help="altitude bin width, ft (default %(default)g)")
    g.add_argument("--top-ft", type=LIMITS["top_ft"], default=d.top_ft,
                   help="top of the profile, ft (default %(default)g)")
    g.add_argument("--max-distance-nm", type=LIMITS["max_distance_nm"], default=d.max_distance_nm,
                   help="reports farther from the own track are not used (default %(default)s)")
    g.add_argument("--variant", choices=VARIANTS, default=d.variant,
                   help="filter speed and direction (the paper) or east/north components")
    g.add_argument("--nominal", metavar="V0_MS,H0_FT,DIR_DEG",
                   help="start the power law (eq. 1) from this nominal wind instead of the "
                        "first observation")
    g.add_argument("--direction-scale", type=float, default=None,
                   help="direction filter variances = speed filter's times this, "
                        "(deg per m/s)² (default " + _by_kind("direction_scale") + ")")
    g.add_argument("--bias-var", type=float, default=d.bias_var, metavar="VAR",
                   help="per-aircraft bias (beyond the paper): its variance, (m/s)²; "
                        "0 = off (default %(default)s)")
    g.add_argument("--bias-tau-s", type=float, default=d.bias_tau_s, metavar="SECONDS",
                   help="per-aircraft bias: correlation time (default %(default)s)")
    g.add_argument("--tune-wind", action="store_true",
                   help="choose R_alt, Q and α from the data (--tune-objective; the "
                        "likelihood also fits the direction scale and a per-aircraft bias)"
                        + ("; applied only when, each fifth of the aircraft left out of the "
                           "profile in turn, it predicts their reports better than the given "
                           "settings (viz-app score --tune-wind tests it on aircraft outside "
                           "the fit)" if own_track
                           else "; in each split, of its training aircraft"))
    g.add_argument("--tune-objective", choices=("auto", *OBJECTIVES), default="auto",
                   help="what --tune-wind fits to: the innovation likelihood, the "
                        "leave-aircraft-out score (held-out), or auto: held-out for Mode-S-"
                        "derived winds, likelihood for reported winds (default auto)")
    if own_track:
        g.add_argument("--profile-every", type=LIMITS["profile_every"], default=60.0,
                       metavar="SECONDS",
                       help="JSON: one profile row every SECONDS from the first observation "
                       "(default %(default)g)")


def given_noise(args: argparse.Namespace) -> frozenset[str]:
    """The noise settings (R_alt, α, Q) given on the command line; the rest follow the kind."""
    return frozenset(name for name in NOISE_FIELDS if getattr(args, name, None) is not None)


def settings_from_args(args: argparse.Namespace,
                       observations: WindObservations | None = None) -> WindSettings:
    """The settings of the options; R_alt, α, Q and the direction scale not given: the
    defaults for the kind of ``observations`` (Mode-S-derived winds' when None)."""
    base = WindSettings()
    noise: dict[str, float] = {}
    for name in NOISE_FIELDS:
        given = getattr(args, name, None)
        noise[name] = float(getattr(base, name) if given is None else given)
    nominal = None
    if args.nominal:
        v0, h0, d0 = float_list(args.nominal, 3, "--nominal")
        nominal = (LIMITS["nominal_V0"].check(v0, "--nominal V0"),
                   LIMITS["nominal_h0"].check(h0, "--nominal h0"),
                   LIMITS["nominal_direction"].check(d0, "--nominal direction"))
    LIMITS["profile_every"].check(getattr(args, "profile_every", 60.0))
    for option in ("bin_ft", "top_ft", "max_distance_nm"):
        LIMITS[option].check(getattr(args, option))  # also when args come from elsewhere
    for option in ("r_alt", "alpha", "q"):
        LIMITS[option].check(noise[option])
    if not math.isfinite(noise["direction_scale"]):
        raise ParameterError("--direction-scale must be a number")
    for option in ("bias_var", "bias_tau_s"):
        if not math.isfinite(getattr(args, option)):
            raise ParameterError(f"--{option.replace('_', '-')} must be a number")
    check_bins(args.bin_ft, args.top_ft)
    try:
        settings = WindSettings(bin_ft=args.bin_ft, top_ft=args.top_ft, r_alt=noise["r_alt"],
                                alpha=noise["alpha"], q=noise["q"], variant=args.variant,
                                max_distance_nm=args.max_distance_nm, nominal=nominal,
                                direction_scale=noise["direction_scale"], bias_var=args.bias_var,
                                bias_tau_s=args.bias_tau_s)
        _ = settings.speed_params, settings.direction_params  # α, Q, R_alt >= 0
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    if observations is not None:
        settings = with_kind_defaults(settings, observations, given_noise(args))
    return settings


def defaults_note(args: argparse.Namespace, observations: WindObservations
                  ) -> tuple[str, dict[str, object]] | None:
    """The line and JSON that say which kind's defaults are in use (None: all given)."""
    given = given_noise(args)
    used = [name for name in NOISE_FIELDS if name not in given]
    if not used:
        return None
    d = defaults_for(observations)
    mine = [setting_words(name, float(getattr(args, name))) for name in NOISE_FIELDS
            if name in given]
    return (f"wind settings: {d.line(used)}" + (f"; {', '.join(mine)} as given" if mine else ""),
            {**d.to_json(), "used_for": used})


def tune_from_args(flight: Flight, settings: WindSettings, own: OwnTrack,
                   observations: WindObservations | None,
                   label: str = "tuning the wind filter", objective: str = "auto"
                   ) -> TuneResult:
    """``--tune-wind``: the fit checked on held-out aircraft (:func:`core.wind.checked_tuning`),
    with a progress bar on stderr (of the most runs it may take)."""
    bar = ProgressBar(FIT_EVALUATIONS, label)
    try:
        return checked_tuning(flight, settings, own, observations, progress=bar,
                              objective=objective)
    finally:
        bar.close()


def run_wind(args: argparse.Namespace, flight: Flight,
             observations: WindObservations | None = None
             ) -> tuple[WindEstimate | None, list[str]]:
    """The wind estimate, or None with the reason when the file has no usable winds.

    ``observations``: the file's wind observations, when known (a file in parts, whose
    ``flight`` holds only the own track's aircraft).

    With ``--tune-wind`` the settings are first fitted to the file (:mod:`core.wind.tuning`); the
    estimate's settings are the chosen ones, and :attr:`WindEstimate.tuning` holds the fit.
    """
    obs = observations if observations is not None else wind_observations(flight)
    settings = settings_from_args(args, obs)
    own = own_track_from_args(args, flight)
    note = defaults_note(args, obs)
    lines: list[str] = [note[0]] if note is not None else []
    tuning = None
    try:
        if getattr(args, "tune_wind", False):
            tuning = tune_from_args(flight, settings, own, obs,
                                    objective=getattr(args, "tune_objective", "auto"))
            lines += tuning.lines()
            settings = tuning.settings
        est = estimate_wind(flight, settings, own, obs)
    except ValueError as exc:
        return None, [*lines, f"wind: not estimated: {exc}"]
    est.tuning = tuning
    est.defaults = note[1] if note is not None else None
    lines += est.summary_lines()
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


def add_score_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("leave-aircraft-out scoring")
    g.add_argument("--holdout-share", type=float, default=0.2, metavar="SHARE",
                   help="share of the aircraft held out in each split (default %(default)s)")
    g.add_argument("--splits", type=int, default=10, help="random splits (default %(default)s)")
    g.add_argument("--seed", type=int, default=0,
                   help="seed of the first split; split i uses SEED + i (default %(default)s)")
    add_wind_arguments(parser, own_track=False)


def run_score(args: argparse.Namespace, flight: Flight) -> HoldoutScore:
    """``viz-app score``: the filter against the baselines on aircraft it has not seen.

    With ``--tune-wind`` each split's settings are fitted to its training aircraft alone.
    """
    if not (math.isfinite(args.holdout_share) and 0 < args.holdout_share < 1):
        raise ParameterError(f"--holdout-share {args.holdout_share}: must be between 0 and 1")
    if not 1 <= args.splits <= 1000:
        raise ParameterError(f"--splits {args.splits}: must be 1 to 1000")
    obs = wind_observations(flight)
    settings = settings_from_args(args, obs)
    tune = None
    if args.tune_wind:
        def tune(s: WindSettings, data: TuneData) -> WindSettings:
            # the fit --tune-wind makes, checked as it checks, on the training aircraft alone
            return checked_tuning(flight, s, observations=data.obs,
                                  objective=args.tune_objective).settings
    try:
        return score(flight, settings, args.holdout_share, args.splits, args.seed, tune,
                     progress=ProgressBar(args.splits, "scoring splits"), observations=obs)
    except ValueError as exc:
        raise ParameterError(f"{flight.path.name}: cannot score: {exc}") from None
