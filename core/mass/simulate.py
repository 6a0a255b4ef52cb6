"""A straight climb with a known mass and thrust setting, in the project CSV schema (1 Hz).

The truth is integrated with the filter's own physics (``dynamics.advance``: eq. 15–17 with
eq. 20–26), so a simulated flight is estimated without model mismatch. As in the paper's V.A,
by default the wind is zero and the climb rate constant (v_z is held, not an AR(1) process).

Noise: the observables get independent Gaussian noise of the chosen model's σ (eq. 28):
position east/north (σ_x, σ_y), altitude (σ_z), ground velocity east/north (σ_vg), vertical
rate (σ_vz), wind (σ_vw). The wind noise is put on the air vector (tas, heading) so that
ground − air, the way a loader derives the wind, carries exactly n_vw; ``wind_speed`` and
``wind_direction`` (FROM) report that same noisy wind. ``nacp``/``nacv`` are Table III's for the
model. Truth columns: ``mass`` (kg) and ``thrust_setting``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from core.errors import ParameterError
from core.geo import from_enu
from core.mass.dynamics import PointMassState, advance, eta_min
from core.mass.noise import NOISE_MODELS, TABLE_III
from core.mass.performance import performance
from core.units import FPM, FT, KT

WindFunction = Callable[[float, float], tuple[float, float]]  # (t_s, z_m) -> east, north m/s
T_START = 1_500_000_000.0  # s, unix time of the first report


def simulate_climb(typecode: str, mass_kg: float, eta: float, noise: str = "n2", seed: int = 0,
                   duration_s: int = 120, start_alt_ft: float = 6000.0,
                   start_tas_kt: float = 270.0, climb_rate_fpm: float = 2500.0,
                   heading_deg: float = 90.0, origin: tuple[float, float] = (52.3, 4.76),
                   wind: WindFunction | tuple[float, float] = (0.0, 0.0),
                   icao24: str = "5ab737", callsign: str = "SIM001",
                   t_start: float = T_START) -> pd.DataFrame:
    """Simulate a straight climb (module docstring); one row per second, ``duration_s + 1``.

    ``wind`` is (east, north) in m/s or a function of (t_s, z_m). Raises ParameterError for a
    mass outside [OEW, MTOW], η outside [η_min(m), 1] (eq. 27) or an unknown noise model.
    """
    perf = performance(typecode)
    if not perf.oew_kg <= mass_kg <= perf.mtow_kg:
        raise ParameterError(f"mass {mass_kg:g} kg outside [OEW, MTOW] = [{perf.oew_kg:g}, "
                             f"{perf.mtow_kg:g}] kg of {perf.typecode}")
    low = float(eta_min(np.float64(mass_kg), perf))
    if not low - 1e-9 <= eta <= 1.0:
        raise ParameterError(f"thrust setting {eta:g} outside [{low:.3f}, 1] (eq. 27 at "
                             f"{mass_kg:g} kg)")
    key = str(noise).lower()
    if key not in NOISE_MODELS:
        raise ParameterError(f"unknown noise model '{noise}'; choose " + ", ".join(NOISE_MODELS))
    if duration_s < 1:
        raise ParameterError(f"duration must be at least 1 s, got {duration_s}")
    wind_at = wind if callable(wind) else (lambda _t, _z, w=wind: (float(w[0]), float(w[1])))
    n = int(duration_s) + 1
    psi = np.radians(heading_deg)
    tas = start_tas_kt * KT

    def one(v: float) -> np.ndarray:
        return np.array([v], dtype=np.float64)

    w0 = wind_at(0.0, start_alt_ft * FT)
    s = PointMassState(mass_kg=one(mass_kg), eta=one(eta), x_m=one(0.0), y_m=one(0.0),
                       z_m=one(start_alt_ft * FT), vax_ms=one(tas * np.sin(psi)),
                       vay_ms=one(tas * np.cos(psi)), vz_ms=one(climb_rate_fpm * FPM),
                       vwx_ms=one(w0[0]), vwy_ms=one(w0[1]))
    truth = np.empty((n, 8))
    for k in range(n):  # one aircraft, 1 Hz: a loop over time steps, not particles
        wx, wy = wind_at(float(k), float(s.z_m[0]))
        s = s.replace(vwx_ms=one(wx), vwy_ms=one(wy))
        truth[k] = [s.x_m[0], s.y_m[0], s.z_m[0], s.vax_ms[0], s.vay_ms[0], s.vz_ms[0], wx, wy]
        s = advance(s, perf, 1.0)  # eq. 15–17; v_z held constant (V.A)
    model = NOISE_MODELS[key]
    rng = np.random.default_rng(seed)
    sig = model.sigmas
    noisy = {name: truth[:, j] + sig[j] * rng.standard_normal(n) for j, name in
             enumerate(("x", "y", "z", "vgx", "vgy", "vz", "vwx", "vwy"))}
    noisy["vgx"] = truth[:, 3] + truth[:, 6] + sig[3] * rng.standard_normal(n)
    noisy["vgy"] = truth[:, 4] + truth[:, 7] + sig[4] * rng.standard_normal(n)
    air_x, air_y = noisy["vgx"] - noisy["vwx"], noisy["vgy"] - noisy["vwy"]
    lat, lon, _ = from_enu(noisy["x"], noisy["y"], noisy["z"], *origin)
    nacp, nacv = TABLE_III[key]
    return pd.DataFrame({
        "timestamp": t_start + np.arange(n, dtype=float),
        "icao24": icao24,
        "latitude": lat,
        "longitude": lon,
        "altitude": noisy["z"] / FT,
        "callsign": callsign,
        "typecode": perf.typecode,
        "groundspeed": np.hypot(noisy["vgx"], noisy["vgy"]) / KT,
        "track": np.degrees(np.arctan2(noisy["vgx"], noisy["vgy"])) % 360.0,
        "vertical_rate": noisy["vz"] / FPM,
        "tas": np.hypot(air_x, air_y) / KT,
        "heading": np.degrees(np.arctan2(air_x, air_y)) % 360.0,
        "nacp": nacp,
        "nacv": nacv,
        "wind_speed": np.hypot(noisy["vwx"], noisy["vwy"]) / KT,
        "wind_direction": (np.degrees(np.arctan2(noisy["vwx"], noisy["vwy"])) + 180.0) % 360.0,
        "mass": mass_kg,
        "thrust_setting": eta,
    })
