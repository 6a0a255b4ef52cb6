"""Shared numpy core: flight data, the wind-profile Kalman filter, the mass/thrust particle filter.

Nothing in ``core`` imports viser or any GUI: the browser app reads the snapshots computed here.

The public API (what the app and a user's script import; the rest is internal):

- ``core``: :func:`load_flight` and :class:`Flight`, a file in parts on Dask
  (:func:`is_parts`, :func:`list_parts`, :func:`read_parts`), the user-facing errors, the
  progress bar, the watch on numba's compiles that says why a first run is long
  (:func:`watching_compiles`, :func:`listen_for_compiles`, :data:`FIRST_RUN`),
  the limits of every option (:data:`LIMITS`, :func:`check_bins`, :func:`check_particles`)
  and of input files (:func:`file_cap`),
  safe output files (:func:`open_output`, :func:`write_output`), small input files read
  as regular files to a byte cap (:func:`read_regular`, :class:`NotReadable`),
  the local frame (:func:`to_enu`, :func:`from_enu`), the terminal-area scenario
  (:func:`simulate_tma`, :func:`write_tma`, its target's :data:`TARGET_ICAO24`), the BLAS
  thread limit a command sets first (:func:`limit_blas_threads`);
- ``core.wind``: the wind-profile Kalman filter (in 't Veld et al.);
- ``core.mass``: the mass/thrust particle filter (Sun et al.);
- ``core.units``: unit constants (NM, FT, KT, FPM, G0).

The names of ``core`` itself are loaded on first use, so that ``import core.errors`` stays
cheap for a command line that fails early.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from core.compile_notice import FIRST_RUN, CompileWatch, listen_for_compiles, watching_compiles
    from core.errors import FlightDataError, ParameterError
    from core.flight import Flight, load_flight
    from core.flight_parts import is_parts, list_parts
    from core.geo import from_enu, to_enu
    from core.limits import LIMITS, check_bins, check_particles, file_cap
    from core.magnetic import declination_deg
    from core.output_file import check_output, open_output, write_output
    from core.parts_on_dask import read_parts
    from core.progress import ProgressBar
    from core.regular_file import NotReadable, read_regular
    from core.scenario_tma import TARGET_CALLSIGN, TARGET_ICAO24, simulate_tma, write_tma
    from core.threads import limit_blas_threads

_WHERE = {
    "FlightDataError": "core.errors", "ParameterError": "core.errors",
    "Flight": "core.flight", "load_flight": "core.flight", "is_parts": "core.flight_parts",
    "list_parts": "core.flight_parts",
    "read_parts": "core.parts_on_dask",
    "from_enu": "core.geo", "to_enu": "core.geo",
    "declination_deg": "core.magnetic",
    "LIMITS": "core.limits", "check_bins": "core.limits", "check_particles": "core.limits",
    "file_cap": "core.limits",
    "open_output": "core.output_file", "write_output": "core.output_file",
    "check_output": "core.output_file",
    "ProgressBar": "core.progress",
    "CompileWatch": "core.compile_notice", "FIRST_RUN": "core.compile_notice",
    "watching_compiles": "core.compile_notice", "listen_for_compiles": "core.compile_notice",
    "NotReadable": "core.regular_file", "read_regular": "core.regular_file",
    "simulate_tma": "core.scenario_tma", "write_tma": "core.scenario_tma",
    "TARGET_ICAO24": "core.scenario_tma", "TARGET_CALLSIGN": "core.scenario_tma",
    "limit_blas_threads": "core.threads",
}

__all__ = ["FIRST_RUN", "LIMITS", "TARGET_CALLSIGN", "TARGET_ICAO24", "CompileWatch", "Flight",
           "FlightDataError", "NotReadable", "ParameterError", "ProgressBar", "check_bins",
           "check_output",
           "check_particles", "declination_deg", "file_cap", "from_enu", "is_parts",
           "limit_blas_threads", "list_parts", "listen_for_compiles", "load_flight",
           "open_output", "read_parts", "read_regular", "simulate_tma", "to_enu",
           "watching_compiles", "write_output", "write_tma"]


def __getattr__(name: str) -> object:
    if name not in _WHERE:
        raise AttributeError(f"module 'core' has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value
