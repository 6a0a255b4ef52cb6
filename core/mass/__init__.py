"""The mass/thrust particle filter of Sun et al.: the public API of the mass side.

One aircraft's climb in, mass and thrust setting with their spread out::

    from core import load_flight
    from core.mass import MassSettings, estimate_mass

    est = estimate_mass(load_flight("sample_flights/climb_fuelflow_a320.csv"),
                        MassSettings(particles=20_000, seed=1))
    print(est.mass_kg, est.mass_std_kg)

Step by step: :func:`prepare_mass_run` gives the segment and the :class:`FilterParams`, and
:func:`run_mass_filter` yields a :class:`MassSnapshot` per second (or :func:`initialise` and
:func:`step` by hand). :func:`segment_posterior` gives what the segment and the prior say about
(m, η) without the kernel, a check on the filter's answer; :func:`climb_posterior` multiplies
the evidence of every piece of the climb into one take-off mass; :func:`segment_separation`
says whether a segment's data separate m and η at all.
"""

from core.mass.answer import (
    AGREE_SIGMA,
    ANSWERS,
    CLIMB,
    FILTER,
    POSTERIOR,
    FilterAnswer,
    answerer,
    climb_may_answer,
    utc_clock,
)
from core.mass.answer import why as answer_why
from core.mass.climb_posterior import (
    PIECE_THRUST_ERROR,
    ClimbPosterior,
    answered_by_climb,
    climb_posterior,
)
from core.mass.collapse import (
    COLLAPSE_ESS,
    DEPLETION,
    Collapse,
    collapse_of,
    depletion,
    round_up_125,
    warning_of,
)
from core.mass.consistency import StepConsistency, coverage
from core.mass.dynamics import (
    STATE_FIELDS,
    TABLE_IV,
    ARParams,
    PointMassState,
    eta_min,
    ridge_eta,
    ridge_of_cloud,
)
from core.mass.estimate import (
    EVIDENCE,
    MassEstimate,
    MassRun,
    answered_by_posterior,
    choose_by_evidence,
    converged_after,
    estimate_mass,
    prepare_mass_run,
    run_prepared,
)
from core.mass.filter import (
    FilterState,
    MassSnapshot,
    initialise,
    run_mass_filter,
    step,
)
from core.mass.liftoff import LiftOff, airports_near, liftoff_evidence
from core.mass.misfit import MISFIT_INSIDE, Misfit, misfit_of
from core.mass.noise import NOISE_MODELS, OBSERVABLES, NoiseModel, Observable, noise_model
from core.mass.params import ETA_ALLOWANCE_SIGMAS, FilterParams, Observation
from core.mass.performance import (
    Performance,
    check_aircraft_type,
    known_types,
    performance,
    usable_types,
)
from core.mass.segment import (
    NO_CLIMB,
    ClimbSegment,
    NotApplicable,
    WindProfile,
    climb_segment,
    file_type,
    no_climb,
)
from core.mass.segment_posterior import (
    SegmentPosterior,
    pieces_posterior,
    prior_density,
    ridge_centre,
    segment_posterior,
)
from core.mass.separation import Separation, segment_separation, separation_of
from core.mass.settings import (
    DEFAULT_SEGMENT_CHOICE,
    KERNELS,
    MAX_THRUST_ERROR,
    NOISE_CHOICES,
    REDUCED_TAKEOFF_FLOOR,
    SEGMENT_CHOICES,
    THRUST_ERROR,
    MassSettings,
)
from core.mass.simulate import simulate_climb
from core.mass.target import check_target, pick_target
from core.mass.whole_climb import (
    WholeClimbEstimate,
    climb_pieces,
    estimate_segments,
    estimate_whole_climb,
)
from core.mass.window import SegmentWindow
from core.resampling import RESAMPLERS, effective_sample_size, resample

__all__ = [
    "AGREE_SIGMA",
    "ANSWERS",
    "CLIMB",
    "COLLAPSE_ESS",
    "DEFAULT_SEGMENT_CHOICE",
    "DEPLETION",
    "ETA_ALLOWANCE_SIGMAS",
    "EVIDENCE",
    "FILTER",
    "KERNELS",
    "MAX_THRUST_ERROR",
    "MISFIT_INSIDE",
    "NOISE_CHOICES",
    "NOISE_MODELS",
    "NO_CLIMB",
    "OBSERVABLES",
    "PIECE_THRUST_ERROR",
    "POSTERIOR",
    "REDUCED_TAKEOFF_FLOOR",
    "RESAMPLERS",
    "SEGMENT_CHOICES",
    "STATE_FIELDS",
    "TABLE_IV",
    "THRUST_ERROR",
    "ARParams",
    "ClimbPosterior",
    "ClimbSegment",
    "Collapse",
    "FilterAnswer",
    "FilterParams",
    "FilterState",
    "LiftOff",
    "MassEstimate",
    "MassRun",
    "MassSettings",
    "MassSnapshot",
    "Misfit",
    "NoiseModel",
    "NotApplicable",
    "Observable",
    "Observation",
    "Performance",
    "PointMassState",
    "SegmentPosterior",
    "SegmentWindow",
    "Separation",
    "StepConsistency",
    "WholeClimbEstimate",
    "WindProfile",
    "airports_near",
    "answer_why",
    "answered_by_climb",
    "answered_by_posterior",
    "answerer",
    "check_aircraft_type",
    "check_target",
    "choose_by_evidence",
    "climb_may_answer",
    "climb_pieces",
    "climb_posterior",
    "climb_segment",
    "collapse_of",
    "converged_after",
    "coverage",
    "depletion",
    "effective_sample_size",
    "estimate_mass",
    "estimate_segments",
    "estimate_whole_climb",
    "eta_min",
    "file_type",
    "initialise",
    "known_types",
    "liftoff_evidence",
    "misfit_of",
    "no_climb",
    "noise_model",
    "performance",
    "pick_target",
    "pieces_posterior",
    "prepare_mass_run",
    "prior_density",
    "resample",
    "ridge_centre",
    "ridge_eta",
    "ridge_of_cloud",
    "round_up_125",
    "run_mass_filter",
    "run_prepared",
    "segment_posterior",
    "segment_separation",
    "separation_of",
    "simulate_climb",
    "step",
    "usable_types",
    "utc_clock",
    "warning_of",
]
