"""Export of the current estimates: CSV (one long table) and JSON (``viz-app estimate --json``).

CSV columns (:data:`CSV_COLUMNS`), one row per

- ``section = "wind"``: report time and altitude bin: ``t`` (unix s), ``k`` (s since the first
  observation), ``altitude_ft``, ``speed_ms``, ``speed_var`` ((m/s)²), ``direction_deg`` (FROM),
  ``direction_var`` (deg²), ``u_ms``/``v_ms`` (east/north, toward); report times are
  ``est.report_times(every_s)``, the same rows as the JSON;
- ``section = "mass"``: particle-filter step: ``t`` (unix s, or seconds from the segment start
  when taken from a ``MassEstimate.history``), ``mass_kg``, ``mass_std_kg``, ``eta``, ``eta_std``,
  ``ess``.

Cells of the other section are empty. Both functions accept None for a missing estimate.
"""

from __future__ import annotations

import dataclasses
import io
import json
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from core import Flight
from core.mass import MassEstimate, MassSettings, MassSnapshot
from core.wind import WindEstimate, WindSettings

WIND_COLUMNS = ["t", "k", "altitude_ft", "speed_ms", "speed_var", "direction_deg",
                "direction_var", "u_ms", "v_ms"]
MASS_COLUMNS = ["t", "mass_kg", "mass_std_kg", "eta", "eta_std", "ess"]
CSV_COLUMNS = ["section", *dict.fromkeys(WIND_COLUMNS + MASS_COLUMNS)]


@dataclass
class SessionState:
    """What a tab's export buttons write: a copy taken under the tab's lock."""

    flight: Flight
    wind: WindEstimate | None
    wind_settings: WindSettings
    time_s: float  # unix s of the current time
    mass_snapshots: list[MassSnapshot] = field(default_factory=list)
    mass_settings: MassSettings | None = None  # of the mass run exported
    mass_truth: dict[str, float | None] | None = None
    target: str | None = None


def wind_frame(est: WindEstimate, every_s: float = 60.0) -> pd.DataFrame:
    """The wind profile rows (module docstring) of a ``WindEstimate``."""
    k = est.report_times(every_s)
    p = est.at_seconds(k)
    alts = np.asarray(est.bins.altitude_ft, dtype=float)
    nt, nb = len(k), len(alts)
    return pd.DataFrame({
        "section": "wind",
        "t": np.repeat(p.t, nb),
        "k": np.repeat(k, nb),
        "altitude_ft": np.tile(alts, nt),
        "speed_ms": p.speed_ms.ravel(),
        "speed_var": p.speed_var.ravel(),
        "direction_deg": p.direction_deg.ravel(),
        "direction_var": p.direction_var.ravel(),
        "u_ms": p.u_ms.ravel(),
        "v_ms": p.v_ms.ravel(),
    })


def mass_frame(mass: MassEstimate | list[MassSnapshot]) -> pd.DataFrame:
    """Mass rows from a list of ``MassSnapshot`` or a ``MassEstimate`` (its ``history``)."""
    if isinstance(mass, list | tuple):
        snaps = list(mass)
        cols = {"t": [s.t for s in snaps], "mass_kg": [s.mass_mean_kg for s in snaps],
                "mass_std_kg": [s.mass_std_kg for s in snaps],
                "eta": [s.eta_mean for s in snaps], "eta_std": [s.eta_std for s in snaps],
                "ess": [s.ess for s in snaps]}
    else:
        hist = mass.history
        cols = {"t": hist["t"], "mass_kg": hist["mass_kg"], "mass_std_kg": hist["mass_std_kg"],
                "eta": hist["eta"], "eta_std": hist["eta_std"], "ess": hist["ess"]}
    frame = pd.DataFrame({k: np.asarray(v, dtype=float) for k, v in cols.items()})
    frame.insert(0, "section", "mass")
    return frame


def estimates_csv(est: WindEstimate | None,
                  mass_snapshots: MassEstimate | list[MassSnapshot] | None = None,
                  every_s: float = 60.0) -> bytes:
    """The wind profile (``est``, a ``WindEstimate`` or None) and mass history as CSV bytes."""
    parts = []
    if est is not None:
        parts.append(wind_frame(est, every_s))
    if mass_snapshots is not None:
        parts.append(mass_frame(mass_snapshots))
    frame = (pd.concat(parts, ignore_index=True) if parts else pd.DataFrame())
    frame = frame.reindex(columns=CSV_COLUMNS)
    buf = io.StringIO()
    frame.to_csv(buf, index=False, float_format="%.10g")
    return buf.getvalue().encode("utf-8")


def estimates_json(est: WindEstimate | None,
                   mass_result: MassEstimate | dict[str, object] | None = None,
                   every_s: float = 60.0) -> bytes:
    """``{"wind": est.to_json(), "mass": mass_result.to_json()}``, as ``viz-app estimate``."""
    out: dict[str, object] = {}
    if est is not None:
        out["wind"] = est.to_json(every_s)
    if mass_result is not None:
        out["mass"] = mass_result.to_json() if hasattr(mass_result, "to_json") else mass_result
    return (json.dumps(out, allow_nan=False) + "\n").encode("utf-8")


def mass_json(snapshots: list[MassSnapshot], t0: float | None = None,
              info: Mapping[str, object] | None = None) -> dict[str, object]:
    """The ``"mass"`` key from snapshots, with :class:`MassEstimate`'s field names.

    ``history.t`` is seconds from ``t0`` (default: the first snapshot); ``info`` (target,
    settings) is copied in front.
    """
    frame = mass_frame(snapshots)
    start = float(frame["t"].iloc[0]) if t0 is None else float(t0)
    last = frame.iloc[-1]
    hist = {c: frame[c].tolist() for c in MASS_COLUMNS}
    hist["t"] = (frame["t"] - start).tolist()
    return {**(info or {}), "mass_kg": float(last["mass_kg"]),
            "mass_std_kg": float(last["mass_std_kg"]),
            "eta": float(last["eta"]), "eta_std": float(last["eta_std"]), "history": hist}


def export_csv(state: SessionState) -> bytes:
    """:func:`estimates_csv` of a tab's state."""
    return estimates_csv(state.wind, state.mass_snapshots or None)


def export_json(state: SessionState) -> bytes:
    """:func:`estimates_json` of a session's state: the wind estimate and the mass steps so far."""
    mass = None
    if state.mass_snapshots:
        settings = dataclasses.asdict(state.mass_settings) if state.mass_settings else {}
        mass = mass_json(state.mass_snapshots, info={"icao24": state.target, **settings})
    return estimates_json(state.wind, mass)


__all__ = ["CSV_COLUMNS", "SessionState", "estimates_csv", "estimates_json", "export_csv",
           "export_json", "mass_frame", "mass_json", "wind_frame"]
