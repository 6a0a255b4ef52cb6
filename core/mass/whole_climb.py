"""One take-off mass from the whole climb: the filter on successive segments, fuel in between.

Neither paper does this. The climb is cut into pieces (``segment.successive_windows``: every
straight climb above 1,500 ft in consecutive pieces of at most 120 s, plus the take-off segment
when the track shows its lift-off, ``core.mass.liftoff``). The particle filter runs on each
piece and gives a mass m_k ± σ_k at the piece's middle t_k. The fuel burnt from the
reference time t_ref to t_k, F_k = ∫ FuelFlow dt with openap's ``FuelFlow(ac).enroute(mass,
tas, alt, vs, dT)`` along the observed seconds (at the mass m_k; TAS from the air vector, else
the ground speed), turns it into a take-off mass M_k = m_k + F_k.

t_ref is the lift-off (the first second 100 ft above the lowest report) for an aircraft seen
below 5,000 ft, else its first report: the mass reported is the mass at t_ref.

Combination: the weighted mean M = Σ w_k M_k, w_k ∝ 1/(σ_k² + τ²), with τ² the pieces'
disagreement beyond their own σ (the DerSimonian–Laird estimate of a random-effects
meta-analysis; 0 when they agree, and then w is inverse-variance). The pieces share the thrust
model, whose error (σ_T) is in every σ_k and does not average out; the spread is therefore taken
as fully correlated, Σ w_k σ_k, and the pieces' visible disagreement is added:
σ² = (Σ w_k σ_k)² + Σ w_k (M_k − M)². A piece whose cloud collapsed (a σ far below its
disagreement with the others) then cannot make the whole claim more than the data show: with
inverse-variance weights alone it did (a B737 climb 17 % off at ±631 kg, docs).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from core.flight import Flight
from core.mass.estimate import MassEstimate, _with_changes, estimate_mass
from core.mass.liftoff import liftoff_evidence
from core.mass.segment import (
    TAKEOFF_MIN_AGL_FT,
    NotApplicable,
    WindProfile,
    no_climb,
    per_second,
    successive_windows,
    takeoff_window,
)
from core.mass.settings import MassSettings
from core.mass.target import check_target, pick_target
from core.mass.window import SegmentWindow
from core.units import FPM, FT, KT


@dataclass(frozen=True)
class WholeClimbEstimate:
    """The take-off mass from every piece of the climb (module docstring)."""

    icao24: str
    typecode: str
    t_ref: float  # s, unix: lift-off or first report
    mass_kg: float  # at t_ref
    mass_std_kg: float
    pieces: list[MassEstimate]
    fuel_kg: list[float]  # burnt from t_ref to each piece's middle
    truth_mass_kg: float | None  # truth at t_ref when the file has it

    @property
    def eta(self) -> float:
        """The pieces' η, weighted as the masses."""
        w = self._weights()
        return float(np.dot(w, [p.eta for p in self.pieces]))

    def _weights(self) -> np.ndarray:
        return combination_weights(
            np.array([p.mass_kg + (f if np.isfinite(f) else 0.0)
                      for p, f in zip(self.pieces, self.fuel_kg, strict=True)]),
            np.array([p.mass_std_kg for p in self.pieces]))

    def summary_lines(self) -> list[str]:
        lines = [f"mass: {self.icao24} ({self.typecode}), whole climb in {len(self.pieces)} "
                 f"pieces, take-off mass {self.mass_kg:,.0f} ± {self.mass_std_kg:,.0f} kg, "
                 f"η {self.eta:.3f}"]
        for p, f in zip(self.pieces, self.fuel_kg, strict=True):
            flag = (", WARNING collapsed cloud" if p.collapsed
                    else ", WARNING the model does not fit" if p.misfits else "")
            lines.append(f"mass:   {p.segment[1] - p.segment[0]:4.0f} s piece "
                         f"({p.segment_choice}): {p.mass_kg:,.0f} ± {p.mass_std_kg:,.0f} kg "
                         f"+ {f:,.0f} kg fuel burnt before{flag}")
        notes = [p.warning() for p in self.pieces]
        flagged = [i for i, n in enumerate(notes) if n]
        if flagged:  # the first such piece's note says what to do
            lines.insert(1, f"mass: WARNING in {len(flagged)} of {len(self.pieces)} pieces, "
                         f"e.g. piece {flagged[0] + 1}: {notes[flagged[0]]}")
        if self.truth_mass_kg is not None:
            err = 100.0 * (self.mass_kg - self.truth_mass_kg) / self.truth_mass_kg
            lines.append(f"mass: truth in file {self.truth_mass_kg:,.0f} kg ({err:+.1f} %)")
        return lines

    def to_json(self) -> dict[str, object]:
        return {"icao24": self.icao24, "segment_choice": "whole", "typecode": self.typecode,
                "t_ref": self.t_ref,
                "mass_kg": self.mass_kg, "mass_std_kg": self.mass_std_kg, "eta": self.eta,
                "pieces": [{"segment": list(p.segment), "mass_kg": p.mass_kg,
                            "mass_std_kg": p.mass_std_kg, "eta": p.eta, "fuel_kg": f,
                            "takeoff_config": p.segment_choice == "takeoff",
                            "collapsed": p.collapsed, "misfit": p.misfits}
                           for p, f in zip(self.pieces, self.fuel_kg, strict=True)]}


def true_airspeed_ms(sec: pd.DataFrame) -> np.ndarray:
    """Per second: |ground − wind| where the wind is known, else the ground speed (m/s)."""
    gx, gy = sec["vgx_ms"].to_numpy(), sec["vgy_ms"].to_numpy()
    wx, wy = sec["vwx_ms"].to_numpy(), sec["vwy_ms"].to_numpy()
    air = np.hypot(gx - wx, gy - wy)
    return np.where(np.isfinite(air), air, np.hypot(gx, gy))


def fuel_flow_kg_s(typecode: str, sec: pd.DataFrame, mass_kg: float | np.ndarray
                   ) -> np.ndarray:
    """openap ``FuelFlow.enroute`` at each row of a per-second table (kg/s), at ``mass_kg``:
    (rows,) for one mass, (masses, rows) for an array of them (one call).

    Gaps (NaN speed or altitude) take the value of the neighbouring seconds (linear); NaN
    everywhere when the table has no speed or altitude at all.
    """
    import openap

    tas = pd.Series(true_airspeed_ms(sec)).interpolate(limit_direction="both").to_numpy()
    alt = sec["z_m"].interpolate(limit_direction="both").to_numpy()
    vz = sec["vz_ms"].interpolate(limit_direction="both").fillna(0.0).to_numpy()
    dT = sec["dT_k"].to_numpy() if "dT_k" in sec else np.zeros(len(sec))
    masses = np.atleast_1d(np.asarray(mass_kg, dtype=float))
    shape = (len(sec),) if np.ndim(mass_kg) == 0 else (len(masses), len(sec))
    if not (np.isfinite(tas).any() and np.isfinite(alt).any()):
        return np.full(shape, np.nan)
    n = len(masses)
    flow = openap.FuelFlow(typecode.lower()).enroute(
        mass=np.repeat(masses, len(sec)), tas=np.tile(tas / KT, n), alt=np.tile(alt / FT, n),
        vs=np.tile(vz / FPM, n), dT=np.tile(dT, n))
    return np.asarray(flow, dtype=float).reshape(shape)


def fuel_burnt_kg(typecode: str, sec: pd.DataFrame, i_from: int, i_to: int,
                  mass_kg: float) -> float:
    """Fuel (kg) burnt over rows [i_from, i_to) of a per-second table (:func:`fuel_flow_kg_s`)."""
    if i_to <= i_from:
        return 0.0
    flow = fuel_flow_kg_s(typecode, sec.iloc[i_from:i_to], mass_kg)
    if not np.isfinite(flow).any():
        return float("nan")
    return float(np.nansum(flow))  # kg/s over 1-s rows


def reference_row(sec: pd.DataFrame) -> int:
    """Row of t_ref: lift-off for an aircraft seen below 5,000 ft, else the first report."""
    alt = sec["alt_ft"].to_numpy()
    if np.isfinite(alt).any() and np.nanmin(alt) < 5000.0:
        above = np.flatnonzero(alt >= np.nanmin(alt) + TAKEOFF_MIN_AGL_FT)
        if above.size:
            return int(above[0])
    return int(np.flatnonzero(np.isfinite(alt))[0])


def combination_weights(masses: np.ndarray, stds: np.ndarray) -> np.ndarray:
    """w_k ∝ 1/(σ_k² + τ²), summing to 1, with τ² the pieces' spread beyond their own σ
    (DerSimonian–Laird): 0 when they agree (then w is inverse-variance), large when a piece
    reports a σ far below its disagreement with the others, whose weight then cannot carry
    the whole."""
    masses = np.asarray(masses, dtype=float)
    stds = np.maximum(np.asarray(stds, dtype=float), 1.0)
    w = 1.0 / stds ** 2
    fixed = float(np.dot(w, masses) / w.sum())
    q = float(np.dot(w, (masses - fixed) ** 2))
    tau2 = max(0.0, (q - (len(masses) - 1)) / (w.sum() - np.dot(w, w) / w.sum()))
    w = 1.0 / (stds ** 2 + tau2)
    return w / w.sum()


def combine(masses: np.ndarray, stds: np.ndarray) -> tuple[float, float]:
    """Random-effects mean M and the spread √((Σ w σ)² + Σ w (M_k − M)²) (module docstring,
    :func:`combination_weights`)."""
    masses = np.asarray(masses, dtype=float)
    stds = np.maximum(np.asarray(stds, dtype=float), 1.0)
    w = combination_weights(masses, stds)
    mean = float(np.dot(w, masses))
    scatter = float(np.dot(w, (masses - mean) ** 2))
    return mean, float(np.sqrt(np.dot(w, stds) ** 2 + scatter))


def climb_target(flight: Flight, target: str | None) -> str:
    """``target`` (icao24) checked against the file, else :func:`pick_target`'s choice.

    Raises NotApplicable when nothing climbs, ParameterError for an icao24 not in the file.
    """
    if target is None:
        target = pick_target(flight)
        if target is None:
            raise NotApplicable(no_climb(flight))
    return check_target(flight, target)


def climb_pieces(flight: Flight, target: str, wind_profile: WindProfile | None = None) -> int:
    """How many pieces the whole climb of ``target`` is cut into (``successive_windows``)."""
    return len(successive_windows(per_second(flight, target, wind_profile)[0]))


def estimate_whole_climb(flight: Flight, settings: MassSettings | None = None, *,
                         target: str | None = None, aircraft: str | None = None,
                         wind_profile: WindProfile | None = None, max_pieces: int = 16,
                         progress: Callable[[int, int], None] | None = None,
                         **changes: Any) -> WholeClimbEstimate:
    """The filter on each piece of the climb and one take-off mass (module docstring).

    ``settings`` (with ``changes``, as :func:`estimate_mass`) apply to every piece; piece k
    runs with seed ``settings.seed + k``. ``max_pieces`` bounds the work (the first pieces are
    kept); ``progress(k, pieces)`` after each piece. Raises NotApplicable when the climb has
    no usable piece.
    """
    settings = _with_changes(settings, changes)
    target = climb_target(flight, target)
    sec, _ = per_second(flight, target, wind_profile)
    shown = liftoff_evidence(flight.track(target)).shown  # a take-off piece only after one
    windows = [("takeoff", w) for w in [takeoff_window(sec) if shown else None] if w is not None]
    windows += [("longest", w) for w in successive_windows(sec)]
    windows = windows[:max_pieces]
    if not windows:
        raise NotApplicable(f"{target} has no straight climb to cut into pieces")
    ref = reference_row(sec)
    t = sec["t"].to_numpy()
    pieces, fuel, takeoff_masses = [], [], []
    for k, (choice, (start, stop)) in enumerate(windows):
        est = estimate_mass(flight, settings, target=target, aircraft=aircraft,
                            segment=(float(t[start]), float(t[stop - 1])),
                            wind_profile=wind_profile, seed=settings.seed + k,
                            segment_choice=choice)
        middle = (start + stop) // 2
        burnt = fuel_burnt_kg(est.typecode, sec, ref, middle, est.mass_kg)
        pieces.append(est)
        fuel.append(burnt)
        takeoff_masses.append(est.mass_kg + (0.0 if not np.isfinite(burnt) else burnt))
        if progress is not None:
            progress(k + 1, len(windows))
    mass, std = combine(np.array(takeoff_masses), np.array([p.mass_std_kg for p in pieces]))
    truth = sec["mass"].to_numpy(dtype=float)
    truth_ref = float(truth[ref]) if np.isfinite(truth[ref]) else None
    return WholeClimbEstimate(icao24=target, typecode=pieces[0].typecode, t_ref=float(t[ref]),
                              mass_kg=mass, mass_std_kg=std, pieces=pieces, fuel_kg=fuel,
                              truth_mass_kg=truth_ref)


def estimate_segments(flight: Flight, settings: MassSettings | None = None, *,
                      target: str | None = None, aircraft: str | None = None,
                      segment: SegmentWindow | tuple[float, float] | None = None,
                      wind_profile: WindProfile | None = None,
                      progress: Callable[[int, int], None] | None = None,
                      **changes: Any) -> MassEstimate | WholeClimbEstimate:
    """The estimate for ``settings.segment_choice`` (``SEGMENT_CHOICES``).

    "whole" without a ``segment``: :func:`estimate_whole_climb`. Otherwise
    :func:`estimate_mass`, whose :func:`prepare_mass_run` resolves "auto": the take-off
    segment when the aircraft is seen from lift-off, else the longest straight climb above
    1,500 ft (docs/models/mass.md: the take-off segment was the closest on the recorded flights).
    """
    settings = _with_changes(settings, changes)
    if settings.segment_choice == "whole" and segment is None:
        return estimate_whole_climb(flight, settings, target=target, aircraft=aircraft,
                                    wind_profile=wind_profile, progress=progress)
    return estimate_mass(flight, settings, target=target, aircraft=aircraft, segment=segment,
                         wind_profile=wind_profile, progress=progress)
