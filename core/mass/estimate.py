"""Mass and thrust setting of one aircraft of a flight file: segment, noise model, filter run.

``converged_after_s`` (seconds from the segment start): the first time t_c after which, at
every later step, the mass mean stays within ±2 % of its final value AND the mass standard
deviation stays below half the prior's, (MTOW − OEW)/√12 / 2. None when that never happens
(then the estimate should not be trusted as converged).

``consistency`` (``core.mass.consistency``): the run's log evidence log p̂(y_1:T | y_0) and the
share of observed components inside the predictive 95 % interval. ``noise_model="evidence"``
runs n1–n4 on the same seed and data and keeps the run of highest log evidence (the Bayes
choice between the four models under equal prior odds); the four runs' numbers are kept in
``evidence``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from core.errors import ParameterError
from core.flight import Flight
from core.mass.answer import CLIMB, FILTER, POSTERIOR, FilterAnswer, utc_clock
from core.mass.collapse import Collapse, collapse_of, few_at_end, warning_of
from core.mass.dynamics import TABLE_IV, fit_ar_params
from core.mass.filter import FilterParams, run_mass_filter
from core.mass.liftoff import liftoff_evidence
from core.mass.misfit import Misfit, misfit_of
from core.mass.noise import NOISE_MODELS
from core.mass.noise import noise_model as choose_noise_model
from core.mass.performance import Performance
from core.mass.segment import (
    ClimbSegment,
    NotApplicable,
    WindProfile,
    climb_segment,
    no_climb,
    per_second,
    takeoff_window,
)
from core.mass.segment_posterior import SegmentPosterior
from core.mass.settings import MassSettings
from core.mass.snapshot import MassSnapshot
from core.mass.target import check_target, model_of, pick_target
from core.mass.window import SegmentWindow

CONVERGED_MEAN_TOL = 0.02  # ±2 % of the final mean
TAKEOFF_FLAP_DEG = 10.0  # flap angle of the take-off segment (openap nonclean polar)
CONVERGED_STD_FRACTION = 0.5  # of the prior's standard deviation
EVIDENCE = "evidence"  # noise_model that lets the data choose among n1–n4


@dataclass(frozen=True)
class MassEstimate:
    """The result of :func:`estimate_mass`; ``to_json()`` is the ``"mass"`` key of the CLI."""

    icao24: str
    typecode: str
    noise_model: str
    particles: int
    seed: int
    segment: tuple[float, float]
    mass_kg: float
    mass_std_kg: float
    eta: float
    eta_std: float
    converged_after_s: float | None
    history: dict[str, list[float]]
    wind_source: str
    perf: Performance
    truth_mass_kg: float | None = None
    truth_eta: float | None = None
    segment_choice: str = "longest"
    segment_reason: str = ""  # why that segment (core.mass.liftoff), one line
    temperature_source: str = "ISA"
    thrust_error: float = 0.0
    log_evidence: float = float("nan")
    predictive_inside_95: float | None = None
    evidence: dict[str, dict[str, float | None]] | None = None  # per model, evidence mode only
    collapse: Collapse | None = None  # core.mass.collapse: ESS at the end, collapsed or not
    misfit: Misfit | None = None  # core.mass.misfit: the data outside the predictive intervals
    filter_answer: FilterAnswer | None = None  # the filter's, when the posterior answers
    answer_reason: str = ""  # why that one answers, a few words
    mass_at: float | None = None  # unix s of the whole climb's mass when it answers, else None

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {
            "icao24": self.icao24, "typecode": self.typecode, "noise_model": self.noise_model,
            "particles": self.particles, "seed": self.seed,
            "segment": [self.segment[0], self.segment[1]],
            "mass_kg": self.mass_kg, "mass_std_kg": self.mass_std_kg, "eta": self.eta,
            "eta_std": self.eta_std, "converged_after_s": self.converged_after_s,
            "history": {k: [None if math.isnan(v) else v for v in vals]  # JSON has no NaN
                        for k, vals in self.history.items()},
            "consistency": {"log_evidence": self.log_evidence,
                            "predictive_inside_95": self.predictive_inside_95},
            "segment_choice": self.segment_choice, "segment_reason": self.segment_reason,
            "collapse": None if self.collapse is None else self.collapse.to_json(),
            "misfit": None if self.misfit is None else self.misfit.to_json(),
            "temperature_source": self.temperature_source, "thrust_error": self.thrust_error,
            "answered_by": self.answered_by, "answer_reason": self.answer_reason,
        }
        if self.mass_at is not None:  # the whole climb answers: its mass is at this time
            out["mass_at_unix_s"] = self.mass_at
        if self.filter_answer is not None:
            out["particle_filter"] = self.filter_answer.to_json()
        if self.evidence is not None:
            out["evidence"] = self.evidence
        return out

    def evidence_summary(self) -> dict[str, float | None]:
        """This run's numbers as they appear per model under ``"evidence"``."""
        return {"log_evidence": self.log_evidence,
                "predictive_inside_95": self.predictive_inside_95, "mass_kg": self.mass_kg,
                "mass_std_kg": self.mass_std_kg, "eta": self.eta, "eta_std": self.eta_std}

    @property
    def answered_by(self) -> str:
        """Which estimate m, η above are (``core.mass.answer``)."""
        if self.filter_answer is None:
            return FILTER
        return POSTERIOR if self.mass_at is None else CLIMB

    @property
    def collapsed(self) -> bool:
        return self.collapse is not None and self.collapse.collapsed

    @property
    def misfits(self) -> bool:
        """The model does not fit the data (core.mass.misfit); the coverage of a cloud with few
        particles at the end is not judged, so such a run does not misfit here."""
        return self.misfit is not None and self.misfit.misfit and not few_at_end(self.collapse)

    def warning(self) -> str:
        """Why the ± is not an uncertainty, one line: the note of a cloud with few particles at
        the end, else the misfit's, else a cloud too small for its segment's ("" when none)."""
        return warning_of(self.collapse, self.misfit)

    def summary_lines(self) -> list[str]:
        conv = ("collapsed, not converged" if self.collapsed
                else "the model does not fit, not called converged" if self.misfits
                else "not converged" if self.converged_after_s is None
                else f"converged after {self.converged_after_s:.0f} s")
        lines = [
            f"mass: {self.icao24} ({self.typecode}, {self.perf.name}), segment "
            f"{self.segment[1] - self.segment[0]:.0f} s, noise {self.noise_model}, "
            f"{self.particles} particles, seed {self.seed}, wind from {self.wind_source}, "
            f"temperature from {self.temperature_source}, {self.segment_choice} segment, "
            f"thrust-model error σ_T {100 * self.thrust_error:.0f} %",
            f"mass: m = {self.mass_kg:,.0f} ± {self.mass_std_kg:,.0f} kg "
            + ("" if self.mass_at is None else f"at {utc_clock(self.mass_at)} UTC ")
            + f"(OEW {self.perf.oew_kg:,.0f}, MTOW {self.perf.mtow_kg:,.0f}), "
            f"η = {self.eta:.3f} ± {self.eta_std:.3f}, "
            + (conv if self.filter_answer is None
               else f"from the {self.answered_by} ({self.answer_reason})"),
            f"mass: log evidence {self.log_evidence:,.1f}, "
            + ("no observation inside a predictive interval" if self.predictive_inside_95 is None
               else "predictive coverage not judged (collapsed cloud)"
               if few_at_end(self.collapse) else f"{100 * self.predictive_inside_95:.0f} % of "
               "observations inside the predictive 95 % interval"),
        ]
        if self.filter_answer is not None:
            f = self.filter_answer
            lines.insert(2, f"mass: particle filter beside it: m = {f.mass_kg:,.0f} ± "
                         f"{f.mass_std_kg:,.0f} kg, η = {f.eta:.3f} ± {f.eta_std:.3f}, {conv}")
        if warning := self.warning():  # of the filter's cloud: after the filter's line
            lines.insert(2 + (self.filter_answer is not None), f"mass: WARNING {warning}")
        if self.segment_reason:
            lines.insert(1, f"mass: {self.segment_choice} segment: {self.segment_reason}")
        if self.evidence is not None:
            lines.append("mass: log evidence by noise model: " + ", ".join(
                f"{k} {v['log_evidence']:,.1f}" for k, v in self.evidence.items())
                + f" -> {self.noise_model}")
        if self.truth_mass_kg is not None:
            err = 100.0 * (self.mass_kg - self.truth_mass_kg) / self.truth_mass_kg
            lines.append(f"mass: truth in file {self.truth_mass_kg:,.0f} kg ({err:+.1f} %)"
                         + (f", η {self.truth_eta:.3f}" if self.truth_eta is not None else ""))
        return lines


def kept_filter_answer(est: MassEstimate) -> FilterAnswer:
    """The filter's answer to keep beside a posterior's: the one ``est`` keeps, else its own."""
    return est.filter_answer or FilterAnswer(est.mass_kg, est.mass_std_kg, est.eta,
                                             est.eta_std, est.converged_after_s)


def answered_by_posterior(est: MassEstimate, post: SegmentPosterior, reason: str = ""
                          ) -> MassEstimate:
    """``est`` with the segment posterior's m, η as its answer and the particle filter's kept
    beside it (``core.mass.answer``); ``reason``: why, a few words."""
    return replace(est, mass_kg=post.mass_kg, mass_std_kg=post.mass_std_kg, eta=post.eta_mean,
                   eta_std=post.eta_std, answer_reason=reason,
                   filter_answer=kept_filter_answer(est))


def converged_after(t: np.ndarray, mean: np.ndarray, std: np.ndarray,
                    prior_std: float) -> float | None:
    """The rule of the module docstring; ``t`` from the segment start (s)."""
    final = mean[-1]
    good = (np.abs(mean - final) <= CONVERGED_MEAN_TOL * abs(final)) & (
        std <= CONVERGED_STD_FRACTION * prior_std)
    if not good[-1]:
        return None
    bad = np.flatnonzero(~good)
    first = 0 if bad.size == 0 else int(bad[-1]) + 1
    return float(t[first])


@dataclass(frozen=True)
class MassRun:
    """What a run of the filter needs: the climb segment and the parameters."""

    segment: ClimbSegment
    params: FilterParams
    settings: MassSettings
    segment_choice: str = "longest"  # the one flown: "longest" or "takeoff"
    segment_reason: str = ""  # why that one (core.mass.liftoff), one line


def prepare_mass_run(flight: Flight, settings: MassSettings | None = None, *,
                     target: str | None = None, aircraft: str | None = None,
                     segment: SegmentWindow | tuple[float, float] | None = None,
                     wind_profile: WindProfile | None = None, **changes: Any) -> MassRun:
    """Pick the target and its climb, and build the filter parameters of ``settings``.

    ``settings``: :class:`MassSettings` (None: the defaults), with ``changes`` (its field names,
    e.g. ``particles=5000``) applied on top. ``target``: icao24, else :func:`pick_target`.
    ``aircraft``: type, else the flight's typecode. ``segment``: the climb segment, a
    :class:`SegmentWindow` or (t0, t1) unix s (None: the one ``settings.segment_choice``
    picks). The segment choice "auto" (and "whole", which runs one piece here) is the take-off
    segment (take-off thrust and ``TAKEOFF_FLAP_DEG`` flaps) when the track shows its lift-off
    (:func:`core.mass.liftoff.liftoff_evidence`), else the longest straight climb; with
    ``segment`` given it is flown as "longest" unless the choice is "takeoff". Raises
    NotApplicable (no usable climb, no type) or ParameterError. ``noise_model`` ``evidence``
    builds n1's run (``estimate_mass`` runs the four).
    """
    settings = _with_changes(settings, changes)
    choice, reason = settings.segment_choice, f"{settings.segment_choice} asked for"
    if segment is not None:
        reason = "segment given"
    if choice in ("auto", "whole"):
        choice = "longest"  # unless the track shows its lift-off (core.mass.liftoff)
        if segment is None:
            target = (target or pick_target(flight) or "").strip().lower() or None
            lift = (liftoff_evidence(flight.track(target)) if target in flight.aircraft
                    else None)
            if lift is None or lift.shown:  # None: no climb above 1,500 ft; try a take-off
                try:
                    run = _prepare(flight, settings, "takeoff", target, aircraft, None,
                                   wind_profile)
                    lift = lift or liftoff_evidence(flight.track(run.segment.icao24))
                    if lift.shown:
                        return replace(run, segment_reason=lift.reason)
                    target = run.segment.icao24
                except NotApplicable:
                    pass
            reason = ("no climb seen from lift-off" if lift is None else lift.reason
                      if not lift.shown else f"{lift.reason}, but no straight climb from it")
    run = _prepare(flight, settings, choice, target, aircraft, segment, wind_profile)
    return replace(run, segment_reason=reason)


def _prepare(flight: Flight, settings: MassSettings, segment_choice: str, target: str | None,
             aircraft: str | None, segment: SegmentWindow | tuple[float, float] | None,
             wind_profile: WindProfile | None) -> MassRun:
    if target is None:
        target = pick_target(flight)
        if target is None and segment_choice == "takeoff":  # seen only up to ~1,500 ft
            target = next((a for a in flight.aircraft
                           if takeoff_window(per_second(flight, a)[0]) is not None), None)
        if target is None:
            raise NotApplicable(no_climb(flight))
    target = check_target(flight, target)
    seg = climb_segment(flight, target, segment=segment, wind_profile=wind_profile,
                        choice=segment_choice)
    typecode = aircraft or seg.typecode
    if not typecode:
        raise NotApplicable(f"aircraft type of {target} unknown: give --aircraft TYPE")
    perf = model_of(target, typecode, given=bool(aircraft))
    noise = (NOISE_MODELS["n1"] if settings.noise_model == EVIDENCE
             else choose_noise_model(settings.noise_model, seg.nacp, seg.nacv))
    ar = TABLE_IV
    if settings.fit_ar:
        tb = seg.table
        ar = fit_ar_params(tb["vz_ms"].to_numpy(), tb["vwx_ms"].to_numpy(),
                           tb["vwy_ms"].to_numpy())
    params = FilterParams.from_settings(settings, perf, noise, ar)
    if segment_choice == "takeoff":
        params = replace(params, takeoff_thrust=True, flap_deg=TAKEOFF_FLAP_DEG)
    return MassRun(seg, params, settings, segment_choice)


def _with_changes(settings: MassSettings | None, changes: dict[str, Any]) -> MassSettings:
    settings = MassSettings() if settings is None else settings
    unknown = sorted(set(changes) - {f.name for f in fields(MassSettings)})
    if unknown:
        raise ParameterError("unknown mass setting " + ", ".join(unknown))
    return replace(settings, **changes) if changes else settings


def estimate_mass(flight: Flight, settings: MassSettings | None = None, *,
                  target: str | None = None, aircraft: str | None = None,
                  segment: SegmentWindow | tuple[float, float] | None = None,
                  wind_profile: WindProfile | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  **changes: Any) -> MassEstimate:
    """Run the particle filter on one aircraft's climb (arguments: :func:`prepare_mass_run`).

    ``noise_model="evidence"``: n1–n4 in turn on the same seed and segment (``progress``
    counts all four runs), the one of highest log evidence returned with all four in
    ``evidence`` (module docstring).
    """
    run = prepare_mass_run(flight, settings, target=target, aircraft=aircraft, segment=segment,
                           wind_profile=wind_profile, **changes)
    if run.settings.noise_model != EVIDENCE:
        return run_prepared(run, progress)
    return choose_by_evidence(run, progress)


def choose_by_evidence(run: MassRun, progress: Callable[[int, int], None] | None = None,
                       snapshots: list[MassSnapshot] | None = None) -> MassEstimate:
    """Run n1–n4 on ``run``'s segment with its seed; the highest log evidence wins.

    ``snapshots``, when given, receives the winner's snapshots, so that whoever shows the run
    need not run it a fifth time; only the best run so far keeps its snapshots meanwhile."""
    runs: dict[str, MassEstimate] = {}
    kept: list[MassSnapshot] = []  # the leader's
    names = list(NOISE_MODELS)
    for k, name in enumerate(names):
        def part(i: int, total: int, k: int = k) -> None:
            if progress is not None:
                progress(k * total + i, len(names) * total)

        one = replace(run, params=replace(run.params, noise=NOISE_MODELS[name]),
                      settings=replace(run.settings, noise_model=name))
        mine: list[MassSnapshot] | None = [] if snapshots is not None else None
        runs[name] = run_prepared(one, part, mine)
        if mine is not None and _best(runs, names) == name:  # the lead changes to it, or not
            kept = mine
    best = _best(runs, names)
    if snapshots is not None:
        snapshots.extend(kept)
    return replace(runs[best], evidence={k: v.evidence_summary() for k, v in runs.items()})


def _best(runs: dict[str, MassEstimate], names: list[str]) -> str:
    """The run of highest finite log evidence (the first of equals), else the last model."""
    finite = {k: v.log_evidence for k, v in runs.items() if np.isfinite(v.log_evidence)}
    return max(finite, key=finite.__getitem__) if finite else names[len(runs) - 1]


def run_prepared(run: MassRun, progress: Callable[[int, int], None] | None = None,
                 keep: list[MassSnapshot] | None = None) -> MassEstimate:
    """One filter run of a prepared segment and parameters (seed: ``run.settings``); its
    snapshots appended to ``keep`` when given."""
    seed = run.settings.seed
    seg, params = run.segment, run.params
    perf, noise, target = params.perf, params.noise, seg.icao24
    hist: dict[str, list[float]] = {k: [] for k in ("t", "mass_kg", "mass_std_kg", "eta",
                                                    "eta_std", "ess", "log_evidence",
                                                    "predictive_inside")}
    steps = []
    total_evidence = 0.0
    for snap in run_mass_filter(seg.observations, params, seed, progress):
        if keep is not None:
            keep.append(snap)
        c = snap.consistency
        total_evidence += c.log_evidence
        hist["t"].append(float(snap.t - seg.t0))
        hist["mass_kg"].append(snap.mass_mean_kg)
        hist["mass_std_kg"].append(snap.mass_std_kg)
        hist["eta"].append(snap.eta_mean)
        hist["eta_std"].append(snap.eta_std)
        hist["ess"].append(snap.ess)
        hist["log_evidence"].append(total_evidence)
        hist["predictive_inside"].append(c.inside / c.observed if c.observed else float("nan"))
        steps.append(c)
    prior_std = (perf.mtow_kg - perf.oew_kg) / np.sqrt(12.0)
    collapse = collapse_of(hist["ess"], int(params.particles))
    misfit = misfit_of(steps)
    conv = None if collapse.collapsed or misfit.misfit else converged_after(
        np.array(hist["t"]), np.array(hist["mass_kg"]), np.array(hist["mass_std_kg"]), prior_std)
    return MassEstimate(
        icao24=target, typecode=perf.typecode, noise_model=noise.name,
        particles=int(params.particles), seed=int(seed), segment=(seg.t0, seg.t1),
        mass_kg=hist["mass_kg"][-1], mass_std_kg=hist["mass_std_kg"][-1], eta=hist["eta"][-1],
        eta_std=hist["eta_std"][-1], converged_after_s=conv, history=hist,
        wind_source=seg.wind_source, perf=perf, truth_mass_kg=seg.truth_mass_kg,
        truth_eta=seg.truth_eta, log_evidence=total_evidence,
        predictive_inside_95=misfit.inside, segment_choice=run.segment_choice,
        segment_reason=run.segment_reason, collapse=collapse, misfit=misfit,
        temperature_source=seg.temperature_source, thrust_error=params.thrust_error)
