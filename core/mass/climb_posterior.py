"""One take-off mass from the whole climb without a kernel: the pieces' evidence multiplied.

One climb segment fixes the m–η ridge, not the place on it (docs/models/mass.md, "Simulated
flights"): the prior decides. Successive pieces of the same climb each have a ridge, and the ridges
differ, because the induced drag (∝ m²/ρv²) weighs differently against the thrust (∝ η) at each
altitude and speed. With m and η the same over the climb, only where the ridges cross do all pieces
fit at once. This module multiplies the pieces' likelihoods
(:func:`core.mass.segment_posterior.pieces_posterior`):

    p(m_ref, η | y) ∝ π(m_ref, η) · Π_k p(y_k | m_ref − F(t), η)

- the pieces: every straight climb above 1,500 ft in consecutive pieces of at most 120 s
  (``segment.successive_windows``), each with the filter's parameters for its seconds (its
  temperature); the take-off segment is left out (another thrust rating, flaps);
- m_ref: the mass at t_ref (``whole_climb.reference_row``: lift-off for an aircraft seen
  below 5,000 ft, else its first report); π is eq. 27 and σ_T at m_ref;
- F(t): the fuel burnt from t_ref to each observation, openap ``FuelFlow.enroute`` along the
  observed seconds at the middle of [OEW, MTOW]; the EKF steps fly at m_ref − F(t). The flow's
  dependence on the mass moves F by about 0.2 % of the mass over ten minutes of climb for a
  mass 15 % below the middle (142 against 151 kg for a C550 at 4,472 kg, 814 against 907 kg
  for a B737 at 45,887 kg); with σ_piece 0, F at the true mass moves that C550's noise-free
  answer from −2.1 % to −1.1 %, well inside the ±6 % that σ_piece 0.005 gives;
- η: the climb's thrust setting, shared by the pieces; the crossing needs the thrust model's
  error to be the same along the climb, and openap's is not on recorded climbs (docs/models/mass.md,
  "Thrust model"). So each piece's η is the climb's η times (1 + δ_k), δ_k ~ N(0, σ_piece²)
  independent (``piece_thrust_error``), on top of the common τ ~ N(1, σ_T²) of the prior.
  Each piece's log-likelihood at a mass is quadratic in η near its maximum (an EKF's evidence
  in a parameter the dynamics take linearly), L − ½ c (η_k − η*)², so δ_k integrates out in
  closed form: L − ½ ln(1 + c η² σ²) − ½ (η − η*)² / (1/c + η² σ²). With σ_piece 0 this is
  the product of the pieces' likelihoods (tested against :func:`pieces_posterior`'s exact
  sum); the larger σ_piece, the more the answer falls back to the prior's place on a ridge.

Neither paper does this; it is an estimator beside the particle filter, not a kernel for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from core.errors import ParameterError
from core.flight import Flight
from core.mass.estimate import _with_changes, prepare_mass_run
from core.mass.params import FilterParams
from core.mass.segment import NotApplicable, WindProfile, per_second, successive_windows
from core.mass.segment_posterior import FINE_DROP, SegmentPosterior, pieces_posterior, prior_density
from core.mass.settings import MassSettings
from core.mass.whole_climb import climb_target, fuel_flow_kg_s, reference_row
from core.units import FT

PIECE_THRUST_ERROR = 0.06  # σ_piece: pooled spread of the recorded climbs (docs/mass_evaluation.md)
ETA_POINTS = 201  # η nodes at each mass of the combined posterior


@dataclass(frozen=True)
class ClimbPosterior:
    """p(m_ref, η | every piece of the climb) (module docstring)."""

    icao24: str
    typecode: str
    t_ref: float  # s, unix: the time the mass refers to
    posterior: SegmentPosterior  # over m_ref
    pieces: list[tuple[float, float]]  # (t0, t1) unix s of each piece
    fuel_kg: list[float]  # burnt from t_ref to each piece's middle
    truth_mass_kg: float | None  # at t_ref, where the file has it
    piece_posteriors: list[SegmentPosterior]  # each piece alone, over m_ref (its ridge)
    piece_altitude_ft: list[float]  # mean altitude of each piece

    @property
    def mass_kg(self) -> float:
        return self.posterior.mass_kg

    @property
    def mass_std_kg(self) -> float:
        return self.posterior.mass_std_kg

    @property
    def eta(self) -> float:
        return self.posterior.eta_mean

    def to_json(self) -> dict[str, object]:
        return {"icao24": self.icao24, "typecode": self.typecode, "t_ref": self.t_ref,
                "mass_kg": self.mass_kg, "mass_std_kg": self.mass_std_kg, "eta": self.eta,
                "eta_std": self.posterior.eta_std, "truth_mass_kg": self.truth_mass_kg,
                "pieces": [{"t0": a, "t1": b, "fuel_burnt_before_kg": f}
                           for (a, b), f in zip(self.pieces, self.fuel_kg, strict=True)]}


def climb_posterior(flight: Flight, settings: MassSettings | None = None, *,
                    target: str | None = None, aircraft: str | None = None,
                    wind_profile: WindProfile | None = None, max_pieces: int = 16,
                    masses: int = 60, piece_thrust_error: float = PIECE_THRUST_ERROR,
                    **changes: Any) -> ClimbPosterior:
    """The whole climb's posterior of the take-off mass (module docstring).

    ``settings`` and ``changes`` as :func:`core.mass.estimate_mass` (the noise model, σ_T,
    the wind); ``max_pieces`` bounds the work (the first pieces are kept). Raises
    NotApplicable when the climb has no piece, ParameterError for an unknown target or a
    negative ``piece_thrust_error``.
    """
    if not piece_thrust_error >= 0.0:
        raise ParameterError(f"piece thrust error must be ≥ 0, got {piece_thrust_error}")
    settings = _with_changes(settings, changes)
    target = climb_target(flight, target)
    sec, _ = per_second(flight, target, wind_profile)
    windows = successive_windows(sec)[:max_pieces]
    if not windows:
        raise NotApplicable(f"{target} has no straight climb above 1,500 ft to cut into pieces")
    t = sec["t"].to_numpy(dtype=float)
    runs = [prepare_mass_run(flight, settings, target=target, aircraft=aircraft,
                             segment=(float(t[a]), float(t[b - 1])), wind_profile=wind_profile)
            for a, b in windows]
    perf = runs[0].params.perf
    ref = reference_row(sec)
    flow = np.nan_to_num(fuel_flow_kg_s(perf.typecode, sec, 0.5 * (perf.oew_kg + perf.mtow_kg)))
    burnt = np.concatenate([[0.0], np.cumsum(flow)])  # kg before each row (1-s rows)
    burnt -= burnt[ref]

    def fuel_at(times: np.ndarray) -> np.ndarray:
        rows = np.clip(np.searchsorted(t, times - 0.5), 0, len(t))
        return burnt[rows]

    posts = [pieces_posterior([(r.segment.observations,
                                fuel_at(np.array([o.t for o in r.segment.observations])))],
                              r.params, masses) for r in runs]
    post = combine_pieces(posts, runs[0].params, piece_thrust_error)
    truth = sec["mass"].to_numpy(dtype=float)
    return ClimbPosterior(
        icao24=target, typecode=perf.typecode, t_ref=float(t[ref]), posterior=post,
        pieces=[(float(t[a]), float(t[b - 1])) for a, b in windows],
        fuel_kg=[float(burnt[(a + b) // 2]) for a, b in windows],
        truth_mass_kg=float(truth[ref]) if np.isfinite(truth[ref]) else None,
        piece_posteriors=posts,
        piece_altitude_ft=[float(np.nanmean([o.z_m for o in r.segment.observations])) / FT
                           for r in runs])


def quadratic_rows(post: SegmentPosterior) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per mass row: (L, η*, c) of the least-squares fit L − ½ c (η − η*)² to the row's
    log-likelihood nodes within ``FINE_DROP`` of its maximum (c ≥ a tiny floor)."""
    rows = len(post.masses_kg)
    peak, centre, curv = np.full(rows, -np.inf), np.zeros(rows), np.full(rows, 1e-6)
    for i in range(rows):
        ll, eta = post.log_likelihood[i], post.eta[i]
        keep = np.isfinite(ll) & (ll >= np.max(ll) - FINE_DROP)
        if keep.sum() < 3:
            if keep.any():
                peak[i], centre[i] = ll[keep].max(), eta[keep][ll[keep].argmax()]
            continue
        x0 = eta[keep].mean()
        a, b, c0 = np.polyfit(eta[keep] - x0, ll[keep], 2)
        if a >= 0.0:  # no curvature: the row's best node, flat
            peak[i], centre[i] = ll[keep].max(), eta[keep][ll[keep].argmax()]
            continue
        curv[i] = -2.0 * a
        centre[i] = x0 - b / (2.0 * a)
        peak[i] = c0 - b * b / (4.0 * a)
    return peak, centre, curv


def combine_pieces(posts: list[SegmentPosterior], params: FilterParams,
                   piece_thrust_error: float, points: int = ETA_POINTS) -> SegmentPosterior:
    """The climb's posterior from each piece's (same mass grid; module docstring)."""
    masses = posts[0].masses_kg
    fits = [quadratic_rows(p) for p in posts]
    s2 = piece_thrust_error ** 2
    low, high = params.eta_bounds(masses, widened=True)
    low = np.asarray(low, dtype=float)
    # the combined maximum's place and width per row (one fixed-point pass for η² σ²)
    eta_bar = np.full(len(masses), 1.0)
    for _ in range(2):
        prec = [1.0 / (1.0 / c + eta_bar ** 2 * s2) for _, _, c in fits]
        eta_bar = np.asarray(sum(w * e for w, (_, e, _) in zip(prec, fits, strict=True))
                             / sum(prec))
    width = 1.0 / np.sqrt(sum(prec))
    lo = np.maximum(eta_bar - 8.0 * width, low)
    hi = np.minimum(eta_bar + 8.0 * width, high)
    empty = lo >= hi
    lo, hi = np.where(empty, low, lo), np.where(empty, high, hi)
    eta = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, points)[None, :]
    ll = np.zeros_like(eta)
    for peak, centre, curv in fits:
        var = 1.0 / curv[:, None] + eta ** 2 * s2
        ll += peak[:, None] - 0.5 * np.log(curv[:, None] * var) \
            - 0.5 * (eta - centre[:, None]) ** 2 / var
    prior = prior_density(masses[:, None], eta, params)
    with np.errstate(divide="ignore"):
        log_post = np.where(np.isfinite(ll), ll, -np.inf) + np.log(prior)
    if not np.isfinite(log_post).any():
        raise ValueError("the climb's likelihood lies outside the prior of eq. 27 everywhere")
    w = np.exp(log_post - log_post.max()) * ((hi - lo) / (points - 1))[:, None]
    return SegmentPosterior(masses, eta, ll, prior, w / w.sum())
