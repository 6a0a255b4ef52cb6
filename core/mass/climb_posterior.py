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
- F(t; m_ref): the fuel burnt from t_ref to each observation, openap ``FuelFlow.enroute``
  along the observed seconds at each mass of the grid; the EKF steps fly at m_ref − F(t).
  The flow at the middle of [OEW, MTOW] for every mass, as it was, moved F by about 0.2 % of
  the mass over ten minutes of climb for a mass 15 % below the middle (151 against 142 kg for
  a C550 at 4,472 kg, 907 against 814 kg for a B737 at 45,887 kg);
- η: the climb's thrust setting, shared by the pieces; the crossing needs the thrust model's
  error to be the same along the climb, and openap's is not on recorded climbs (docs/models/mass.md,
  "Thrust model"). So each piece's η is the climb's η plus δ_k, δ_k ~ N(0, σ_piece²)
  independent (``piece_thrust_error``: the thrust model's error in that piece as a share of
  openap's maximum climb thrust), on top of the common τ ~ N(1, σ_T²) of the prior.
  Each piece's log-likelihood at a mass is quadratic in η near its maximum (an EKF's evidence
  in a parameter the dynamics take linearly), L − ½ c (η_k − η*)², so δ_k integrates out in
  closed form: L − ½ ln(1 + c σ²) − ½ (η − η*)² / (1/c + σ²). With σ_piece 0 this is
  the product of the pieces' likelihoods (tested against :func:`pieces_posterior`'s exact
  sum); the larger σ_piece, the more the answer falls back to the prior's place on a ridge.
  Not η (1 + δ_k): its variance 1/c + η² σ² grows with η, so each piece's ln(1 + c η² σ²)
  (or, taken at the piece's η*, which rises along the ridge, with m) tilts the climb's
  likelihood toward a low η and a light mass, by about K ln η over K pieces wherever the
  pieces agree better than σ_piece says (on the grid's floor: every climb flown with openap's
  engine). On 216 ten-minute climbs drawn from the prior that made the answer light by
  0.18σ on average (1.3 % of the mass); additive, its mean is −0.01σ
  (docs/models/mass_evaluation.md, "Is the ± honest?").
- σ_piece from the climb itself (the default): how far the pieces' ridges disagree is
  evidence on σ_piece. With σ_piece uniform over ``PIECE_ERROR_GRID`` (0.005 to 0.12), the
  climb's likelihood at (m_ref, η) is the mean over the grid of the likelihood at each σ_piece,
  and the answer the Bayesian average of the answers at each: p(σ | y) ∝ p(y | σ), the
  evidence ∫∫ π · Π_k p(y_k | ·) at that σ. It comes out at the grid's floor on climbs flown
  with openap's own engine and at 0.045–0.08 on the recorded A320s, the spread measured over
  their pieces (docs/models/mass_evaluation.md, "Ten minutes of the climb first seen in the
  air"). The floor is the model's own error: eq. 25's L = m g puts the drag 0.1–0.8 % off
  openap's along a climb, a smooth error the pieces' scatter does not show; without it the
  evidence chose 0 on such climbs and its ±2σ missed 5 of 54 (4 of them C550s).

Neither paper does this; it is an estimator beside the particle filter, not a kernel for it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from core.errors import ParameterError
from core.flight import Flight
from core.mass.answer import agreement, climb_answers, climb_why
from core.mass.estimate import (
    MassEstimate,
    _with_changes,
    kept_filter_answer,
    prepare_mass_run,
)
from core.mass.params import FilterParams
from core.mass.segment import NotApplicable, WindProfile, per_second, successive_windows
from core.mass.segment_posterior import (
    FINE_DROP,
    SegmentPosterior,
    mass_grid,
    pieces_posterior,
    prior_density,
)
from core.mass.settings import MassSettings
from core.mass.whole_climb import climb_target, fuel_flow_kg_s, reference_row
from core.units import FT

PIECE_THRUST_ERROR = 0.06  # σ_piece: pooled spread of the recorded climbs (docs/mass_evaluation.md)
# σ_piece's prior: uniform over these; no lower than the force error the model itself makes
# along a climb where the engine is openap's (eq. 25's L = m g: drag 0.1-0.8 % off)
PIECE_ERROR_GRID = (0.005, 0.01, 0.02, 0.03, 0.045, 0.06, 0.08, 0.12)
ETA_POINTS = 201  # η nodes at each mass of the combined posterior (at each σ_piece)


@dataclass(frozen=True)
class ClimbPosterior:
    """p(m_ref, η | every piece of the climb) (module docstring)."""

    icao24: str
    typecode: str
    t_ref: float  # s, unix: the time the mass refers to
    posterior: SegmentPosterior  # over m_ref
    pieces: list[tuple[float, float]]  # (t0, t1) unix s of each piece
    fuel_kg: list[float]  # burnt from t_ref to each piece's middle, at the answer's mass
    truth_mass_kg: float | None  # at t_ref, where the file has it
    piece_posteriors: list[SegmentPosterior]  # each piece alone, over m_ref (its ridge)
    piece_altitude_ft: list[float]  # mean altitude of each piece
    params: FilterParams  # the prior and thrust band the pieces were combined under
    piece_thrust_error: float | None  # σ_piece given, or None: from the evidence
    piece_error_weights: dict[float, float]  # p(σ_piece | y) over the grid ({σ: 1} when given)

    def at_piece_error(self, sigma: float) -> SegmentPosterior:
        """The same pieces combined at another σ_piece (no EKF rerun)."""
        return combine_pieces(self.piece_posteriors, self.params, sigma)

    @property
    def likeliest_piece_error(self) -> float:
        """The σ_piece of the largest weight."""
        return max(self.piece_error_weights, key=self.piece_error_weights.__getitem__)

    @property
    def piece_error_told(self) -> bool:
        """Whether the pieces' spread says which σ_piece (its likeliest carries 30 % or more;
        not so for one piece, or pieces that agree by chance)."""
        return self.piece_error_weights[self.likeliest_piece_error] >= 0.3

    def piece_error_words(self) -> str:
        """σ_piece as the summary gives it: the value given, or the evidence's view of it."""
        if self.piece_thrust_error is not None:
            return f"σ_piece {self.piece_thrust_error:g}"
        w = self.piece_error_weights
        mean = sum(s * p for s, p in w.items())
        if not self.piece_error_told:
            return f"σ_piece: the pieces' spread does not tell (its weights' mean {mean:.3f})"
        return (f"σ_piece from the climb's evidence: likeliest {self.likeliest_piece_error:g} "
                f"({w[self.likeliest_piece_error]:.0%}), mean {mean:.3f}")

    @property
    def agreement(self) -> float:
        """p(σ_piece ≤ AGREE_SIGMA | y) (``core.mass.answer``)."""
        return agreement(self.piece_error_weights)

    @property
    def answers(self) -> bool:
        """Whether it answers in the segment posterior's place (``core.mass.answer``)."""
        return climb_answers(self.piece_error_weights, len(self.pieces))

    def why(self) -> str:
        """Why it answers or not, a few words."""
        return climb_why(self.piece_error_weights, len(self.pieces))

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
                           for (a, b), f in zip(self.pieces, self.fuel_kg, strict=True)],
                "piece_thrust_error": self.piece_thrust_error,
                "piece_error_weights": {f"{s:g}": round(p, 6)
                                        for s, p in self.piece_error_weights.items()}}


def climb_posterior(flight: Flight, settings: MassSettings | None = None, *,
                    target: str | None = None, aircraft: str | None = None,
                    wind_profile: WindProfile | None = None, max_pieces: int = 16,
                    masses: int = 60, piece_thrust_error: float | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    **changes: Any) -> ClimbPosterior:
    """The whole climb's posterior of the take-off mass (module docstring).

    ``settings`` and ``changes`` as :func:`core.mass.estimate_mass` (the noise model, σ_T,
    the wind); ``max_pieces`` bounds the work (the first pieces are kept);
    ``piece_thrust_error`` None: σ_piece from the climb's evidence over ``PIECE_ERROR_GRID``;
    ``progress(k, pieces)`` after each piece. Raises NotApplicable when the climb has no
    piece, ParameterError for an unknown target or a negative ``piece_thrust_error``.
    """
    if piece_thrust_error is not None and not piece_thrust_error >= 0.0:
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
    grid = mass_grid(perf, masses)
    flow = fuel_flow_by_mass(perf.typecode, sec.iloc[:max(windows[-1][1], ref + 1)], grid)
    burnt = np.concatenate([np.zeros((masses, 1)), np.cumsum(flow, axis=1)], axis=1)
    burnt -= burnt[:, ref:ref + 1]  # kg before each row (1-s rows), from t_ref

    def fuel_at(times: np.ndarray) -> np.ndarray:
        rows = np.clip(np.searchsorted(t, times - 0.5), 0, burnt.shape[1] - 1)
        return burnt[:, rows]  # (masses, observations)

    posts = []
    for k, r in enumerate(runs):
        obs = r.segment.observations
        posts.append(pieces_posterior([(obs, fuel_at(np.array([o.t for o in obs])))],
                                      r.params, masses))
        if progress is not None:
            progress(k + 1, len(runs))
    params = runs[0].params
    if piece_thrust_error is None:
        post, weights = combine_over_piece_errors(posts, params)
    else:
        post = combine_pieces(posts, params, piece_thrust_error)
        weights = {float(piece_thrust_error): 1.0}
    truth = sec["mass"].to_numpy(dtype=float)
    return ClimbPosterior(
        icao24=target, typecode=perf.typecode, t_ref=float(t[ref]), posterior=post,
        pieces=[(float(t[a]), float(t[b - 1])) for a, b in windows],
        fuel_kg=[float(np.interp(post.mass_kg, grid, burnt[:, (a + b) // 2]))
                 for a, b in windows],
        truth_mass_kg=float(truth[ref]) if np.isfinite(truth[ref]) else None,
        piece_posteriors=posts,
        piece_altitude_ft=[float(np.nanmean([o.z_m for o in r.segment.observations])) / FT
                           for r in runs],
        params=params, piece_thrust_error=piece_thrust_error, piece_error_weights=weights)


def fuel_flow_by_mass(typecode: str, sec: Any, grid: np.ndarray, cells: int = 200_000
                      ) -> np.ndarray:
    """openap's fuel flow (kg/s) at every row of ``sec`` for each mass of ``grid``
    (masses, rows), no gap left NaN; a few masses a call, so that no call holds more than
    ``cells`` values however long the track."""
    per_call = max(1, cells // max(len(sec), 1))
    return np.nan_to_num(np.concatenate(
        [fuel_flow_kg_s(typecode, sec, grid[i:i + per_call])
         for i in range(0, len(grid), per_call)], axis=0))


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


Fits = list[tuple[np.ndarray, np.ndarray, np.ndarray]]


def eta_range(fits: Fits, params: FilterParams, masses: np.ndarray, piece_thrust_error: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """Per mass row, the η interval that holds the combined likelihood at σ_piece: ±8 of its
    widths about its maximum, inside the widened band."""
    s2 = piece_thrust_error ** 2
    low, high = params.eta_bounds(masses, widened=True)
    low = np.asarray(low, dtype=float)
    prec = [1.0 / (1.0 / c + s2) for _, _, c in fits]
    eta_bar = np.asarray(sum(w * e for w, (_, e, _) in zip(prec, fits, strict=True)) / sum(prec))
    width = 1.0 / np.sqrt(sum(prec))
    lo = np.maximum(eta_bar - 8.0 * width, low)
    hi = np.minimum(eta_bar + 8.0 * width, high)
    empty = lo >= hi
    return np.where(empty, low, lo), np.where(empty, high, hi)


def combined_log_likelihood(fits: Fits, eta: np.ndarray, piece_thrust_error: float
                            ) -> np.ndarray:
    """Σ_k of each piece's quadratic log-likelihood with δ_k integrated out, at the nodes
    ``eta`` (M, E) (module docstring)."""
    s2 = piece_thrust_error ** 2
    ll = np.zeros_like(eta)
    for peak, centre, curv in fits:
        var = 1.0 / curv[:, None] + s2  # η-free: no pull toward a low η (docstring)
        ll += peak[:, None] - 0.5 * np.log(curv[:, None] * var) \
            - 0.5 * (eta - centre[:, None]) ** 2 / var
    return ll


def _posterior(masses: np.ndarray, eta: np.ndarray, ll: np.ndarray, prior: np.ndarray
               ) -> tuple[SegmentPosterior, float]:
    """The posterior on the nodes (rows evenly spaced) under ``prior`` and the log of its
    evidence ∫∫ π p(y | ·), up to the mass grid's spacing (the same for every σ_piece)."""
    with np.errstate(divide="ignore"):
        log_post = np.where(np.isfinite(ll), ll, -np.inf) + np.log(prior)
    if not np.isfinite(log_post).any():
        raise ValueError("the climb's likelihood lies outside the prior of eq. 27 everywhere")
    top = float(log_post.max())
    w = np.exp(log_post - top) * (eta[:, 1] - eta[:, 0])[:, None]
    return SegmentPosterior(masses, eta, ll, prior, w / w.sum()), top + float(np.log(w.sum()))


def answered_by_climb(est: MassEstimate, climb: ClimbPosterior) -> MassEstimate:
    """``est`` with the whole climb's m (at ``climb.t_ref``), η as its answer, the truth at
    that time where the file has it, and the particle filter's answer kept beside it
    (``core.mass.answer``)."""
    return replace(est, mass_kg=climb.mass_kg, mass_std_kg=climb.mass_std_kg, eta=climb.eta,
                   eta_std=climb.posterior.eta_std, answer_reason=climb.why(),
                   filter_answer=kept_filter_answer(est), mass_at=climb.t_ref,
                   truth_mass_kg=climb.truth_mass_kg)


def combine_pieces(posts: list[SegmentPosterior], params: FilterParams,
                   piece_thrust_error: float, points: int = ETA_POINTS) -> SegmentPosterior:
    """The climb's posterior from each piece's (same mass grid; module docstring)."""
    return combine_fitted([quadratic_rows(p) for p in posts], posts[0].masses_kg, params,
                          piece_thrust_error, points)[0]


def combine_fitted(fits: Fits, masses: np.ndarray, params: FilterParams,
                   piece_thrust_error: float, points: int) -> tuple[SegmentPosterior, float]:
    """The climb's posterior at σ_piece from the pieces' :func:`quadratic_rows`, and the log
    of its evidence (up to a constant that is the same for every σ_piece)."""
    lo, hi = eta_range(fits, params, masses, piece_thrust_error)
    eta = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, points)[None, :]
    return _posterior(masses, eta, combined_log_likelihood(fits, eta, piece_thrust_error),
                      prior_density(masses[:, None], eta, params))


def combine_over_piece_errors(posts: list[SegmentPosterior], params: FilterParams,
                              grid: tuple[float, ...] = PIECE_ERROR_GRID,
                              points: int = ETA_POINTS
                              ) -> tuple[SegmentPosterior, dict[float, float]]:
    """The climb's posterior with σ_piece uniform over ``grid`` and p(σ_piece | y) on it
    (module docstring). Each σ_piece's posterior on η nodes of its own (a sharp one keeps its
    resolution), weighted by p(σ_piece | y); at every node the likelihood is the grid's mean of
    the likelihoods at each σ_piece."""
    masses = posts[0].masses_kg
    fits = [quadratic_rows(p) for p in posts]
    parts = [combine_fitted(fits, masses, params, s, points) for s in grid]
    log_z = np.array([z for _, z in parts])
    p = np.exp(log_z - log_z.max())
    p /= p.sum()
    eta = np.concatenate([post.eta for post, _ in parts], axis=1)
    prior = np.concatenate([post.prior for post, _ in parts], axis=1)
    weights = np.concatenate([w * post.weights for w, (post, _) in zip(p, parts, strict=True)],
                             axis=1)
    lls = np.stack([combined_log_likelihood(fits, eta, s) for s in grid])
    top = np.max(lls, axis=0)
    top = np.where(np.isfinite(top), top, 0.0)
    with np.errstate(divide="ignore"):
        ll = top + np.log(np.mean(np.exp(lls - top), axis=0))
    order = np.argsort(eta, axis=1, kind="stable")  # each row's nodes in order of η
    eta, ll, prior, weights = (np.take_along_axis(a, order, axis=1)
                               for a in (eta, ll, prior, weights))
    post = SegmentPosterior(masses, eta, ll, prior, weights / weights.sum())
    return post, {float(s): float(x) for s, x in zip(grid, p, strict=True)}
