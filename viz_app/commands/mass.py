"""The mass filter's options of ``viz-app estimate`` and its ``"mass"`` JSON key.

``viz_app/cli.py`` wires these into ``viz-app``. Bad parameters raise
:class:`core.errors.ParameterError` (one line for the user).
"""

from __future__ import annotations

import argparse
import dataclasses

from core import LIMITS, Flight, ParameterError, ProgressBar, check_particles
from core.mass import (
    ANSWERS,
    CLIMB,
    EVIDENCE,
    KERNELS,
    NOISE_CHOICES,
    NOISE_MODELS,
    PIECE_THRUST_ERROR,
    POSTERIOR,
    RESAMPLERS,
    SEGMENT_CHOICES,
    ClimbPosterior,
    MassEstimate,
    MassSettings,
    NotApplicable,
    SegmentPosterior,
    SegmentWindow,
    WholeClimbEstimate,
    WindProfile,
    answer_why,
    answered_by_climb,
    answered_by_posterior,
    answerer,
    choose_by_evidence,
    climb_may_answer,
    climb_pieces,
    climb_posterior,
    estimate_segments,
    prepare_mass_run,
    run_prepared,
    segment_posterior,
    segment_separation,
    separation_of,
)

SEGMENT_FORMS = "T0,T1 in unix s, or +S0,+S1 in s since the aircraft's first report"


def parse_segment(text: str | None) -> SegmentWindow | None:
    """``"T0,T1"`` (unix s) or ``"+S0,+S1"`` (s since the first report) -> SegmentWindow.

    Both ends in the same form; ParameterError when it does not parse.
    """
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    signs = {p.startswith("+") for p in parts}
    if len(parts) != 2 or len(signs) != 1 or any(p in ("", "+") for p in parts):
        raise ParameterError(f"--segment expects {SEGMENT_FORMS}, got '{text}'")
    try:
        t0, t1 = (float(p) for p in parts)
    except ValueError:
        raise ParameterError(f"--segment expects {SEGMENT_FORMS}, got '{text}'") from None
    try:
        window = SegmentWindow(t0, t1, relative=signs == {True})
    except ParameterError as exc:
        raise ParameterError(f"--segment {text}: {exc}") from None
    for t in (t0, t1):  # finite and in order (above); within the table's range
        LIMITS["segment"].check(t, "--segment")
    return window


def add_estimate_arguments(parser: argparse.ArgumentParser) -> None:
    """The mass filter's options of ``viz-app estimate``."""
    d = MassSettings()
    g = parser.add_argument_group("mass and thrust (particle filter)")
    g.add_argument("--target", metavar="ICAO24", help="aircraft to estimate (default: the "
                   "one with the longest straight climb)")
    g.add_argument("--aircraft", metavar="TYPE", help="ICAO type designator (default: the "
                   "flight's typecode), e.g. B737, A320, C550")
    g.add_argument("--particles", type=LIMITS["particles"], default=d.particles, metavar="N",
                   help="particle count (default %(default)s, the paper's size; the run's "
                   "cost grows with it, and the summary says when it is too few)")
    g.add_argument("--noise-model", default=d.noise_model, choices=NOISE_CHOICES,
                   help="auto: from NACp/NACv; evidence: run n1-n4 and keep the one of "
                   "highest log evidence")
    g.add_argument("--resampling", default=d.resampling, choices=tuple(RESAMPLERS),
                   help="resampling scheme (default %(default)s, the paper's)")
    g.add_argument("--seed", type=LIMITS["seed"], default=d.seed, metavar="S",
                   help="random seed of the particle filter (default %(default)s)")
    g.add_argument("--kernel", default=d.kernel, choices=KERNELS,
                   help="kernel on m and η: liu-west (default; shrinks toward the mean so "
                   "the reported σ is honest) or paper (eq. 40 random walk)")
    g.add_argument("--kernel-sigma", type=LIMITS["kernel_sigma"], metavar="KG",
                   help="σ of the paper kernel's random walk on the mass, kg (default: the "
                   "paper's 0.004 of MTOW - OEW); it also sets the floor of the Liu-West "
                   "kernel's spread")
    g.add_argument("--segment", metavar="T0,T1", help=f"climb segment: {SEGMENT_FORMS} "
                   "(e.g. +60,+180); default: the automatic one")
    g.add_argument("--segment-choice", default=d.segment_choice, choices=SEGMENT_CHOICES,
                   help="automatic segment: takeoff (first straight climb after lift-off, "
                   "take-off thrust and flaps), longest (longest straight climb above "
                   "1,500 ft) or whole (the whole climb in pieces, one take-off mass); default "
                   f"{d.segment_choice} (takeoff when seen from lift-off, else longest)")
    g.add_argument("--thrust-error", type=LIMITS["thrust_error"], default=d.thrust_error,
                   metavar="SIGMA",
                   help="relative error σ_T of the thrust model (default "
                   f"{d.thrust_error:g}, measured on recorded A320 climbs; 0.02 suits a flight "
                   "simulated with openap's physics)")
    g.add_argument("--segment-posterior", action="store_true",
                   help="also give the segment posterior of (m, η) without the kernel "
                        "(core.mass.segment_posterior; under 1 s); with --segment-choice "
                        "whole, the whole climb's posterior of the take-off mass "
                        "(core.mass.climb_posterior; about 0.4 s a piece)")
    g.add_argument("--answer", default=d.answer, choices=ANSWERS,
                   help="which estimate answers: auto (default: the particle filter on the "
                   "take-off segment, the segment posterior on any other, or the whole "
                   "climb's posterior where the climb's pieces agree, where each does "
                   "better; the filter's answer is printed beside it), filter or posterior")
    g.add_argument("--piece-thrust-error", type=piece_error, default=EVIDENCE,
                   metavar="SIGMA",
                   help="for the whole climb's posterior: the thrust model's error that "
                   "changes from piece to piece, as a share of openap's maximum climb thrust, "
                   "or evidence (default: weighed by the climb's "
                   "own evidence over 0.005-0.12; it comes out at 0.005 on flights simulated "
                   f"with openap's physics, near {PIECE_THRUST_ERROR:g} on recorded ones)")


def piece_error(text: str) -> float | str:
    """argparse ``type=`` of ``--piece-thrust-error``: ``evidence`` or a σ in range."""
    return EVIDENCE if text.strip().lower() == EVIDENCE else LIMITS["piece_thrust_error"](text)


def run_estimate(args: argparse.Namespace, flight: Flight,
                 wind_profile: WindProfile | None = None) -> tuple[dict | None, list[str]]:
    """The ``"mass"`` JSON dict (or None when it does not apply) and summary lines."""
    check_particles(args.particles)  # the settings check the rest (core.limits)
    given = getattr(args, "piece_thrust_error", EVIDENCE)
    sigma = (None if given == EVIDENCE
             else LIMITS["piece_thrust_error"].check(given, "--piece-thrust-error"))
    settings = MassSettings(noise_model=args.noise_model, particles=args.particles,
                            resampling=args.resampling, seed=args.seed, kernel=args.kernel,
                            sigma_kernel_mass_kg=getattr(args, "kernel_sigma", None),
                            thrust_error=args.thrust_error, segment_choice=args.segment_choice,
                            answer=getattr(args, "answer", "auto"))
    segment = parse_segment(args.segment)
    posterior = getattr(args, "segment_posterior", False)
    run = None
    try:
        bar = ProgressBar(1, "mass filter")
        if not (settings.segment_choice == "whole" and segment is None):
            # the run prepared once, for the filter, the separation and the posterior
            run = prepare_mass_run(flight, settings, target=args.target,
                                   aircraft=args.aircraft, segment=segment,
                                   wind_profile=wind_profile)
            est: MassEstimate | WholeClimbEstimate = (
                choose_by_evidence(run, bar) if settings.noise_model == EVIDENCE
                else run_prepared(run, bar))
        else:
            est = estimate_segments(flight, settings, target=args.target,
                                    aircraft=args.aircraft, segment=segment,
                                    wind_profile=wind_profile, progress=bar)
    except NotApplicable as why:
        return None, [f"mass: not estimated: {why}"]
    if run is None or not isinstance(est, MassEstimate):
        assert isinstance(est, WholeClimbEstimate)
        out, lines = est.to_json(), est.summary_lines()
        return out, lines + (_climb_posterior(args, flight, settings, est, out, wind_profile,
                                              sigma) if posterior else [])
    params = run.params
    if settings.noise_model == EVIDENCE:  # the model the evidence chose, as the estimate
        params = dataclasses.replace(params, noise=NOISE_MODELS[est.noise_model])
    obs = run.segment.observations
    answers = answerer(settings.answer, run.segment_choice)
    post: SegmentPosterior | None = None
    failed: list[str] = []  # why an estimate that should answer could not
    if posterior or answers == POSTERIOR:
        try:
            post = segment_posterior(obs, params)
        except ValueError as why:  # the filter's answer stands without it
            failed.append(f"mass: the segment posterior cannot answer ({why}): the particle "
                          "filter's answer stands")
    if answers == POSTERIOR and post is not None:  # core.mass.answer
        est = answered_by_posterior(est, post, answer_why(settings.answer, run.segment_choice))
    climb: ClimbPosterior | None = None
    if answers == POSTERIOR and climb_may_answer(settings.answer, settings.segment_choice,
                                                 run.segment_choice, segment is not None):
        climb, why_not = _asked_climb(args, flight, settings, est, wind_profile)
        failed += [why_not] if why_not else []
        if climb is not None and climb.answers:
            est = answered_by_climb(est, climb)
    out, lines = est.to_json(), est.summary_lines() + failed
    out.update(kernel=settings.kernel, kernel_sigma_mass_kg=run.params.kernel_m,
               resampling=settings.resampling)
    try:  # a check on the answer: when it cannot be made, the answer stands without it
        sep = (separation_of(post, obs[-1].t - obs[0].t) if post is not None
               else segment_separation(obs, params))
    except ValueError as why:
        sep = None
        lines.append(f"mass: whether the segment separates m and η not judged: {why}")
    if sep is not None:
        out["separation"] = sep.to_json()
        if sep.note() and not (est.collapsed or est.misfits) and est.answered_by != CLIMB:
            at = next(i for i, line in enumerate(lines) if line.startswith("mass: m = "))
            lines.insert(at + 1, f"mass: NOTE {sep.note()}")  # after the answer it qualifies
    if climb is not None:
        out["climb_posterior"] = climb.to_json()
        if not climb.answers:
            lines.append(f"mass: whole climb's posterior beside it ({climb.why()}): m = "
                         f"{climb.mass_kg:,.0f} ± {climb.mass_std_kg:,.0f} kg, η = "
                         f"{climb.eta:.3f} ± {climb.posterior.eta_std:.3f}")
    elif run.segment_choice != "takeoff" and segment is None:  # a climb seen in the air
        pieces = climb_pieces(flight, est.icao24, wind_profile)
        if pieces >= 2:
            lines.append(f"mass: the climb has {pieces} pieces of up to 120 s; "
                         "--segment-choice whole --segment-posterior crosses their m–η ridges "
                         "for one take-off mass")
    if post is not None and (posterior or est.answered_by == CLIMB):
        out["segment_posterior"] = post.to_json()
        lines.append(f"mass: segment posterior without the kernel: m = {post.mass_kg:,.0f} ± "
                     f"{post.mass_std_kg:,.0f} kg, η = {post.eta_mean:.3f} ± "
                     f"{post.eta_std:.3f}")
    return out, lines


def _asked_climb(args: argparse.Namespace, flight: Flight, settings: MassSettings,
                 est: MassEstimate, wind_profile: WindProfile | None
                 ) -> tuple[ClimbPosterior | None, str]:
    """The whole climb's posterior that may answer (σ_piece from its evidence,
    ``core.mass.answer``), or None where the climb has no piece ("") or it cannot be computed
    (a summary line that says why: the answer above stands)."""
    if settings.noise_model == EVIDENCE:  # the model the evidence chose for the segment
        settings = dataclasses.replace(settings, noise_model=est.noise_model)
    try:
        return climb_posterior(flight, settings, target=est.icao24, aircraft=args.aircraft,
                               wind_profile=wind_profile,
                               progress=ProgressBar(1, "whole climb posterior")), ""
    except NotApplicable:
        return None, ""
    except ValueError as why:
        return None, f"mass: the whole climb's posterior cannot answer ({why}): the " \
            f"{est.answered_by}'s answer stands"


def _climb_posterior(args: argparse.Namespace, flight: Flight, settings: MassSettings,
                     est: WholeClimbEstimate, out: dict, wind_profile: WindProfile | None,
                     sigma: float | None) -> list[str]:
    """The whole climb's posterior (σ_piece ``sigma``, checked; None: from the evidence) into
    ``out["climb_posterior"]``; its summary lines."""
    if settings.noise_model == EVIDENCE:  # the model the evidence chose for the first piece
        settings = dataclasses.replace(settings, noise_model=est.pieces[0].noise_model)
    try:
        post = climb_posterior(flight, settings, target=est.icao24, aircraft=args.aircraft,
                               wind_profile=wind_profile, piece_thrust_error=sigma)
    except NotApplicable as why:
        return [f"mass: no posterior of the whole climb: {why}"]
    out["climb_posterior"] = post.to_json()
    return [f"mass: whole climb's posterior without the kernel ({len(post.pieces)} pieces, "
            f"{post.piece_error_words()}): take-off mass {post.mass_kg:,.0f} ± "
            f"{post.mass_std_kg:,.0f} kg, η = {post.eta:.3f} ± {post.posterior.eta_std:.3f}"]
