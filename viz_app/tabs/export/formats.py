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

A tab's export (:func:`export_csv`, :func:`export_json`) also records every setting it was
made with (:func:`export_settings`: the file, the time shown, the target, the wind filter's α,
Q, R_alt, bins and the rest, the mass filter's noise model, kernel, seed, N and the rest): the
JSON under ``"settings"``, the CSV as ``# key: value`` lines above the header (read it with
``pandas.read_csv(path, comment="#")``). :func:`export_name` names the file by flight, time
and the main settings, in the characters ``A-Z a-z 0-9 . _ -`` only.
"""

from __future__ import annotations

import dataclasses
import io
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime

import numpy as np
import pandas as pd

from core import Flight
from core.mass import FILTER, POSTERIOR, MassEstimate, MassSettings, MassSnapshot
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
    t_start: float | None = None  # unix s of the file's first report
    own_track: str | None = None  # the own track's label
    aircraft: str | None = None  # the mass target's type, when known
    mass_answer: dict[str, float] | None = None  # a posterior's m, η when it answers
    mass_answered_by: str = POSTERIOR  # which posterior, when ``mass_answer`` is given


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


def _utc(t: float) -> str:
    return datetime.fromtimestamp(float(t), UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def export_settings(state: SessionState) -> dict[str, object]:
    """Everything an export was made with: the file, the time shown (UTC, and seconds since
    the first report), the target and own track, and every wind and mass setting."""
    t0 = state.t_start
    return {
        "flight": state.flight.path.name,
        "time_utc": _utc(state.time_s),
        "time_s": None if t0 is None else round(float(state.time_s) - t0, 3),
        "target": state.target,
        "aircraft_type": state.aircraft,
        "own_track": state.own_track,
        "wind": state.wind_settings.to_json(),
        "mass": (dataclasses.asdict(state.mass_settings) if state.mass_settings is not None
                 else None),
    }


def _flat(d: Mapping[str, object], prefix: str = "") -> list[tuple[str, object]]:
    out: list[tuple[str, object]] = []
    for k, v in d.items():
        if isinstance(v, Mapping):
            out += _flat(v, f"{prefix}{k}.")
        else:
            out.append((f"{prefix}{k}", v))
    return out


def settings_lines(state: SessionState) -> str:
    """:func:`export_settings` as ``# key: value`` lines (the CSV's preamble)."""
    lines = ["# viz-app export: the settings these estimates were made with"]
    for k, v in _flat(export_settings(state)):
        text = json.dumps(v, ensure_ascii=False) if not isinstance(v, str) else v
        lines.append(f"# {k}: {text}".replace("\n", " "))
    return "\n".join(lines) + "\n"


_UNSAFE = re.compile(r"[^A-Za-z0-9.-]+")
NAME_MAX = 120  # characters of a file name before its extension


def _safe(part: object) -> str:
    return _UNSAFE.sub("-", str(part)).strip(".-") or "x"


def export_name(state: SessionState, ext: str, time_s: float | None = None,
                kind: str = "") -> str:
    """``FLIGHT_TIME_SETTINGS[_KIND].EXT``: the file's stem, the UTC time (``time_s`` or the
    state's), α, Q, R_alt and the bin width of the wind filter, the noise model, kernel, seed
    and N of the mass filter; safe characters only, at most :data:`NAME_MAX` before ``.EXT``."""
    w = state.wind_settings
    parts = [_safe(state.flight.path.stem)[:40],
             datetime.fromtimestamp(float(state.time_s if time_s is None else time_s),
                                    UTC).strftime("%Y%m%dT%H%M%SZ"),
             f"a{w.alpha:g}", f"q{w.q:g}", f"r{w.r_alt:g}", f"b{w.bin_ft:g}"]
    m = state.mass_settings
    if m is not None:
        parts += [m.noise_model, m.kernel, f"s{m.seed}", f"N{m.particles}"]
    if kind:
        parts.append(kind)
    name = "_".join(_safe(p) for p in parts)[:NAME_MAX].rstrip("_.-")
    return f"{name}.{_safe(ext)}"


def export_csv(state: SessionState) -> bytes:
    """:func:`settings_lines`, then :func:`estimates_csv` of a tab's state."""
    body = estimates_csv(state.wind, state.mass_snapshots or None)
    return settings_lines(state).encode("utf-8") + body


def export_json(state: SessionState) -> bytes:
    """:func:`estimates_json` of a tab's state (the wind estimate and the mass steps so far),
    with ``"settings"`` (:func:`export_settings`) first."""
    mass = None
    if state.mass_snapshots:
        settings = dataclasses.asdict(state.mass_settings) if state.mass_settings else {}
        mass = mass_json(state.mass_snapshots, info={"icao24": state.target, **settings})
        mass["answered_by"] = FILTER
        if state.mass_answer is not None:  # core.mass.answer: as viz-app estimate's JSON
            mass["particle_filter"] = {k: mass[k] for k in state.mass_answer if k in mass}
            mass.update(state.mass_answer, answered_by=state.mass_answered_by)
    out = json.loads(estimates_json(state.wind, mass))
    return (json.dumps({"settings": export_settings(state), **out}, allow_nan=False)
            + "\n").encode("utf-8")


__all__ = ["CSV_COLUMNS", "NAME_MAX", "SessionState", "estimates_csv", "estimates_json",
           "export_csv", "export_json", "export_name", "export_settings", "mass_frame",
           "mass_json", "settings_lines", "wind_frame"]
