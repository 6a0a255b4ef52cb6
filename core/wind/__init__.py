"""The wind-profile Kalman filter of in 't Veld et al.: the public API of the wind side.

A flight's winds in, a profile with its covariance out::

    from core import load_flight
    from core.wind import WindSettings, estimate_wind

    est = estimate_wind(load_flight("sample_flights/sample.csv"), WindSettings(alpha=1.0))
    snap = est.runs["speed"].snapshot(600)  # second 600: x, P, C, y, e, S, K (WindSnapshot)

One second at a time, by hand: :func:`start_state`, then :func:`predict` and :func:`update`
(``core.wind.step``), equal to the batch run.
"""

from core.vectors import speed_direction_from_uv, uv_from_speed_direction
from core.wind.aircraft_bias import VISIT_GAP_S, BiasSlots
from core.wind.bins import AltitudeBins
from core.wind.consistency import Consistency, Innovations, chi2_bounds
from core.wind.defaults import DEFAULTS as NOISE_DEFAULTS
from core.wind.defaults import (
    NOISE_FIELDS,
    KindDefaults,
    defaults_for,
    report_kind,
    setting_words,
    with_kind_defaults,
)
from core.wind.estimate import (
    DIRECTION_SCALE,
    VARIANTS,
    ProfileAt,
    WindEstimate,
    WindSettings,
    default_settings,
    estimate_wind,
    initial_state,
    run_filters,
    select_observations,
)
from core.wind.evaluation import (
    METHODS,
    UNTUNED,
    HoldoutResult,
    HoldoutScore,
    holdout,
    score,
)
from core.wind.kalman import (
    MIN_REFERENCE_FT,
    POWER_LAW_P,
    JointRun,
    WindFilterParams,
    WindFilterRun,
    power_law,
)
from core.wind.observations import WindObservations, wind_observations
from core.wind.own_track import OwnTrack, airborne, ground_station
from core.wind.snapshot import WindSnapshot
from core.wind.step import WindFilterState, predict, run_by_steps, start_state, update
from core.wind.truth import WindTruthTable, truth_beside, truth_path
from core.wind.tuning import (
    BOUNDS,
    MAX_EVALUATIONS,
    OBJECTIVES,
    HeldOutCheck,
    LikelihoodSurface,
    TuneData,
    TuneResult,
    likelihood_surface,
    tune_wind,
    with_bias,
)
from core.wind.tuning_check import FIT_EVALUATIONS, checked_tuning

__all__ = [
    "BOUNDS",
    "DIRECTION_SCALE",
    "FIT_EVALUATIONS",
    "MAX_EVALUATIONS",
    "METHODS",
    "MIN_REFERENCE_FT",
    "NOISE_DEFAULTS",
    "NOISE_FIELDS",
    "OBJECTIVES",
    "POWER_LAW_P",
    "UNTUNED",
    "VARIANTS",
    "VISIT_GAP_S",
    "AltitudeBins",
    "BiasSlots",
    "Consistency",
    "HeldOutCheck",
    "HoldoutResult",
    "HoldoutScore",
    "Innovations",
    "JointRun",
    "KindDefaults",
    "LikelihoodSurface",
    "OwnTrack",
    "ProfileAt",
    "TuneData",
    "TuneResult",
    "WindEstimate",
    "WindFilterParams",
    "WindFilterRun",
    "WindFilterState",
    "WindObservations",
    "WindSettings",
    "WindSnapshot",
    "WindTruthTable",
    "airborne",
    "checked_tuning",
    "chi2_bounds",
    "default_settings",
    "defaults_for",
    "estimate_wind",
    "ground_station",
    "holdout",
    "initial_state",
    "likelihood_surface",
    "power_law",
    "predict",
    "report_kind",
    "run_by_steps",
    "run_filters",
    "score",
    "select_observations",
    "setting_words",
    "speed_direction_from_uv",
    "start_state",
    "truth_beside",
    "truth_path",
    "tune_wind",
    "update",
    "uv_from_speed_direction",
    "wind_observations",
    "with_bias",
    "with_kind_defaults",
]
