"""A simulated terminal-area hour: arrivals, departures, AMDAR-style winds from a known profile.

``simulate_tma`` returns (reports, wind truth). The reports are the project CSV schema
(``core/flight.py``), one row per report; the truth is the wind profile the reports were drawn
from, every 60 s and every 500 ft. Everything is simulated: no third-party data.

Airport (Schiphol-like, default origin the ARP 52.3086 N, 4.7639 E): one runway, 09/27, in use
as 27 for both arrivals and departures (the truth wind blows from the south-west to west).
Thresholds as offsets from the origin (approximate, not surveyed; they move with ``origin``):

========== ================ ================= ======================
threshold  east, north (m)  ≈ lat, lon (deg)   runway true heading
========== ================ ================= ======================
27         +2294, +890      52.3166, 4.7976    269.8° (27), 89.8° (09)
09         −1171, +879      52.3165, 4.7467
========== ================ ================= ======================

Field elevation is taken as 0 ft (Schiphol's −11 ft is ignored). Start of the hour
:data:`T0` = 2024-06-01 12:00:00 UTC.

Traffic (``seed`` jitters times, routes, types and noise):

- 7 arrivals, one every ~8 min, enter at 8,000 ft about 25–35 NM out along a two-leg route
  (entry → join point on the extended centreline 12 NM east of threshold 27 → threshold).
  Altitude holds 8,000 ft until the 3° path (318 ft/NM of distance to go) is met, then
  follows it to 50 ft over the threshold; TAS 250 kt, slowing to 180 kt at 10 NM and 140 kt
  at 4 NM. Tracks end over the threshold.
- 6 departures lift off 1,800 m past threshold 27 at 160 kt, climb 2,500 ft/min on runway
  heading, turn at 2 NM past the runway end to an exit 40 NM from the origin, level 90 s at
  6,000 ft, climb 2,000 ft/min to 10,000 ft, level 60 s while speeding up to 300 kt, then
  1,500 ft/min until 40 NM out. Their straight climbs are therefore short (< ~2 min).
- The target departure (documented, fixed identity): icao24 :data:`TARGET_ICAO24` ``48a737``,
  callsign :data:`TARGET_CALLSIGN` ``SIM737``, the paper's B737-700 (typecode ``B737``) at
  60,000 kg and η = 0.96 (truth columns ``mass`` and ``thrust_setting`` on all its rows),
  lift-off at :data:`TARGET_LIFTOFF_S` = 900 s, flown by ``core.mass.simulate.simulate_climb``
  (openap's thrust and drag) on runway heading with Σn2 noise and the truth wind, 1 Hz: 24 s
  in take-off configuration (take-off thrust, 10° flaps, 160 kt CAS held, to ~1,450 ft), then
  the clean climb at 2,000 ft/min, constant heading, for 360 s (to ~13,000 ft), straight, no
  turns.

Kinematic aircraft (all but the target's climb): ground track follows the route with a turn
rate of at most 3°/s; TAS per the schedule above; the ground speed solves the wind triangle
for that track and TAS with the truth wind, so they crab. Reports every 2 s (1 Hz for the
target). Noise: position, ground velocity and vertical rate with the σ of the mass filter's
noise model matching the aircraft's NACp/NACv (Table III: (10, 3) → Σn2, (9, 2) → Σn3,
(8, 1) → Σn4); altitude quantised to 25 ft and vertical rate to 64 ft/min as ADS-B does.

Winds (AMDAR style, every row): ``wind_speed``/``wind_direction`` (FROM) are the truth at the
aircraft's position and time plus noise, speed σ :data:`WIND_SPEED_SIGMA_MS` = 2.0 m/s and
direction σ :data:`WIND_DIRECTION_SIGMA_DEG` = 5°, white per report (the target's winds carry
Σn2's σ_vw = 0.75 m/s per component instead, as ``simulate_climb`` does). The air vector
(``tas``, TRUE ``heading``) is the noisy ground vector minus that noisy wind, so ground =
air + reported wind holds on every row to the rounding: a wind derived from the air vector is
the reported one.

Truth profile: :mod:`core.scenario_wind`.

Rounding (keeps the file small; ground = air + wind within ~0.03 kt): lat/lon 6 decimals,
altitude 1, speeds 2, angles 3, vertical rate 0 decimals.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from core.errors import ParameterError
from core.geo import from_enu
from core.mass.noise import NOISE_MODELS, TABLE_III
from core.mass.simulate import simulate_climb
from core.output_file import open_output
from core.scenario_wind import T0, truth_profile, truth_uv
from core.units import FPM, FT, KT, NM
from core.vectors import (
    components,
    course_deg,
    speed_direction_from_uv,
    uv_from_speed_direction,
    wrap_deg,
)
from core.wind.truth import truth_path

SCHIPHOL_ARP = (52.3086, 4.7639)
THRESHOLD_27_ENU_M = (2294.0, 890.0)
THRESHOLD_09_ENU_M = (-1171.0, 879.0)
TARGET_ICAO24 = "48a737"
TARGET_CALLSIGN = "SIM737"
TARGET_LIFTOFF_S = 900.0
TARGET_CLIMB_S = 360
TARGET_TAKEOFF_S = 24  # s of take-off configuration after lift-off (to ~1,450 ft)
WIND_SPEED_SIGMA_MS = 2.0
WIND_DIRECTION_SIGMA_DEG = 5.0
GLIDE_FT_PER_NM = np.tan(np.radians(3.0)) * NM / FT  # 3° path: ≈ 318 ft per NM
MAX_TURN_DEG_S = 3.0
REPORT_EVERY_S = 2
KINEMATIC_TYPES = ("A320", "B738", "E190", "A319", "B739", "E175", "A321", "A20N")
AIRLINES = ("KLM", "TRA", "EZY", "BAW", "DLH", "AFR", "KLC", "SAS")
ROUND = {"latitude": 6, "longitude": 6, "altitude": 1, "groundspeed": 2, "track": 3,
         "vertical_rate": 0, "tas": 2, "heading": 3, "wind_speed": 2, "wind_direction": 3}


# --- kinematic flight along a route --------------------------------------------------------

@dataclass(frozen=True)
class _Plan:
    icao24: str
    callsign: str
    typecode: str
    kind: str  # "arrival" or "departure"
    t_start_s: float  # s since T0 at the first waypoint
    waypoints: tuple[tuple[float, float], ...]  # ENU (m)
    start_alt_ft: float
    start_tas_kt: float
    nacp: int
    nacv: int
    stop_alt_ft: float | None = None  # departure: stop at this altitude (the target's lead-in)


def _floats(uv: tuple[np.ndarray, np.ndarray]) -> tuple[float, float]:
    return float(uv[0]), float(uv[1])


def _bearing(dx: float, dy: float) -> float:
    return float(course_deg(dx, dy))


def _ground_speed(track_deg: float, tas_ms: float, wu: float, wv: float) -> float:
    """|ground| for a ground track and TAS in the wind (u, v): the wind triangle."""
    tx, ty = np.sin(np.radians(track_deg)), np.cos(np.radians(track_deg))
    along, cross = wu * tx + wv * ty, wu * ty - wv * tx
    return float(along + np.sqrt(max(tas_ms**2 - cross**2, 0.0)))


def _arrival_profile(dtg_nm: float, alt_ft: float, gs_ms: float, plan: _Plan
                     ) -> tuple[float, float]:
    """(vertical rate ft/min, commanded TAS kt) of an arrival at ``dtg_nm`` to go."""
    path_ft = 50.0 + GLIDE_FT_PER_NM * dtg_nm
    cmd = min(plan.start_alt_ft, path_ft)
    on_path = path_ft < plan.start_alt_ft
    ff = -GLIDE_FT_PER_NM * gs_ms / KT / 60.0 if on_path else 0.0  # ft/min along the 3° path
    vz = float(np.clip(ff + (cmd - alt_ft) * 6.0, -3000.0, 0.0))  # 10-s altitude correction
    tas = float(np.interp(dtg_nm, [4.0, 10.0, 20.0], [140.0, 180.0, 250.0]))
    return vz, tas


class _DepartureProfile:
    """Climb 2,500 fpm to 6,000 ft, level 90 s, 2,000 fpm to 10,000 ft, level 60 s, 1,500 fpm."""

    def __init__(self) -> None:
        self.level_since: dict[float, float] = {}

    def __call__(self, k: int, alt_ft: float) -> tuple[float, float]:
        for level, hold_s, rate in ((6000.0, 90.0, 2500.0), (10000.0, 60.0, 2000.0)):
            if alt_ft < level - 1e-6:
                return min(rate, (level - alt_ft) * 60.0), 250.0
            since = self.level_since.setdefault(level, k)
            if k - since < hold_s:
                return 0.0, 250.0 if level < 10000.0 else 300.0
        return 1500.0, 300.0


def _fly(plan: _Plan, end_s: float) -> pd.DataFrame:
    """Noise-free 1 Hz truth of a kinematic flight (see module docstring)."""
    wp = np.asarray(plan.waypoints, dtype=float)
    legs = np.hypot(*np.diff(wp, axis=0).T)
    x, y = wp[0]
    track = _bearing(*(wp[1] - wp[0]))
    alt, tas_kt = plan.start_alt_ft, plan.start_tas_kt
    vz_fpm = 0.0
    i = 1
    dep = _DepartureProfile()
    rows = []
    for k in range(4 * 3600):
        t = plan.t_start_s + k
        if t > end_s:
            break
        dx, dy = wp[i] - (x, y)
        dist = float(np.hypot(dx, dy))
        if i < len(wp) - 1:
            turn = abs(wrap_deg(_bearing(*(wp[i + 1] - wp[i])) - _bearing(*(wp[i] - wp[i - 1]))))
            radius = (tas_kt * KT) ** 2 / (9.80665 * np.tan(np.radians(25.0)))
            if dist < max(radius * np.tan(np.radians(turn / 2.0)), 100.0):
                i += 1
                dx, dy = wp[i] - (x, y)
                dist = float(np.hypot(dx, dy))
        elif plan.kind == "arrival" and (dist < 60.0
                                         or abs(wrap_deg(_bearing(dx, dy) - track)) > 90):
            break  # over the threshold
        track = (track + float(np.clip(wrap_deg(_bearing(dx, dy) - track), -MAX_TURN_DEG_S,
                                       MAX_TURN_DEG_S))) % 360.0
        wu, wv = truth_uv(t, alt)
        gs = _ground_speed(track, tas_kt * KT, float(wu), float(wv))
        if plan.kind == "arrival":
            dtg_nm = (dist + float(legs[i:].sum())) / NM
            vz_fpm, tas_cmd = _arrival_profile(dtg_nm, alt, gs, plan)
        else:
            vz_fpm, tas_cmd = dep(k, alt)
            if plan.stop_alt_ft is not None:
                tas_cmd = 200.0
        rows.append((t, x, y, alt, track, gs, vz_fpm, tas_kt, float(wu), float(wv)))
        if plan.stop_alt_ft is not None and alt >= plan.stop_alt_ft:
            break
        if plan.kind == "departure" and np.hypot(x, y) > 40.0 * NM:
            break
        tx, ty = np.sin(np.radians(track)), np.cos(np.radians(track))
        x, y = x + gs * tx, y + gs * ty
        alt = max(alt + vz_fpm / 60.0, 0.0)
        if plan.stop_alt_ft is not None:
            alt = min(alt, plan.stop_alt_ft)
        rate = 2.0 if plan.stop_alt_ft is not None else 1.5  # kt/s
        tas_kt += float(np.clip(tas_cmd - tas_kt, -rate, rate))
    return pd.DataFrame(rows, columns=["t", "x", "y", "alt_ft", "track", "gs_ms", "vz_fpm",
                                       "tas_kt", "wu", "wv"])


def _reports(plan: _Plan, truth: pd.DataFrame, rng: np.random.Generator,
             origin: tuple[float, float], every_s: int, wind_sigma_ms: float | None,
             polar: tuple[float, float] = (WIND_SPEED_SIGMA_MS, WIND_DIRECTION_SIGMA_DEG)
             ) -> pd.DataFrame:
    """Noisy reports of a kinematic truth, thinned to one every ``every_s`` seconds.

    ``wind_sigma_ms``: None for AMDAR-style noise of σ ``polar`` (m/s, deg), else σ per component.
    """
    tr = truth.iloc[int(rng.integers(every_s))::every_s].reset_index(drop=True)
    n = len(tr)
    level = {v: k for k, v in TABLE_III.items()}.get((plan.nacp, plan.nacv), "n3")
    sig = NOISE_MODELS[level]
    x = tr["x"].to_numpy() + sig.sigma_x * rng.standard_normal(n)
    y = tr["y"].to_numpy() + sig.sigma_y * rng.standard_normal(n)
    ge, gn = components(tr["gs_ms"].to_numpy(), tr["track"].to_numpy())
    gx = ge + sig.sigma_vgx * rng.standard_normal(n)
    gy = gn + sig.sigma_vgy * rng.standard_normal(n)
    vz = tr["vz_fpm"].to_numpy() + sig.sigma_vz / FPM * rng.standard_normal(n)
    wu, wv = tr["wu"].to_numpy(), tr["wv"].to_numpy()
    if wind_sigma_ms is None:  # AMDAR: speed and direction errors
        s, d = speed_direction_from_uv(wu, wv)
        s = np.maximum(s + polar[0] * rng.standard_normal(n), 0.0)
        wu, wv = uv_from_speed_direction(s, d + polar[1] * rng.standard_normal(n))
    else:
        wu = wu + wind_sigma_ms * rng.standard_normal(n)
        wv = wv + wind_sigma_ms * rng.standard_normal(n)
    ax, ay = gx - wu, gy - wv  # air = ground − wind
    wind_speed, wind_from = speed_direction_from_uv(wu, wv)
    alt = tr["alt_ft"].to_numpy()
    lat, lon, _ = from_enu(x, y, alt * FT, *origin)
    return pd.DataFrame({
        "timestamp": T0 + tr["t"].to_numpy(),
        "icao24": plan.icao24,
        "latitude": lat,
        "longitude": lon,
        "altitude": np.round(alt / 25.0) * 25.0,
        "callsign": plan.callsign,
        "typecode": plan.typecode,
        "groundspeed": np.hypot(gx, gy) / KT,
        "track": course_deg(gx, gy),
        "vertical_rate": np.round(vz / 64.0) * 64.0,
        "tas": np.hypot(ax, ay) / KT,
        "heading": course_deg(ax, ay),
        "nacp": plan.nacp,
        "nacv": plan.nacv,
        "wind_speed": wind_speed / KT,
        "wind_direction": wind_from,
    })


# --- the scenario --------------------------------------------------------------------------

def _runway() -> tuple[np.ndarray, np.ndarray, float]:
    thr27, thr09 = np.asarray(THRESHOLD_27_ENU_M), np.asarray(THRESHOLD_09_ENU_M)
    return thr27, thr09, _bearing(*(thr09 - thr27))


def _plans(rng: np.random.Generator) -> list[_Plan]:
    thr27, thr09, hdg = _runway()
    along = np.array([np.sin(np.radians(hdg)), np.cos(np.radians(hdg))])
    join = thr27 - 12.0 * NM * along  # on the extended centreline, east of threshold 27
    used: set[str] = {TARGET_ICAO24}
    cats = ((10, 3), (9, 2), (10, 2), (8, 1), (9, 3))

    def ident() -> tuple[str, str]:
        while True:
            icao = f"{int(rng.integers(0x400000, 0x4fffff)):06x}"
            if icao not in used:
                used.add(icao)
                return icao, f"{AIRLINES[int(rng.integers(len(AIRLINES)))]}" \
                             f"{int(rng.integers(100, 9999))}"

    plans = []
    for j, from_deg in enumerate((20.0, 50.0, 80.0, 110.0, 140.0, 160.0, 95.0)):
        b = np.radians(from_deg + rng.uniform(-10.0, 10.0))
        entry = join + rng.uniform(13.0, 23.0) * NM * np.array([np.sin(b), np.cos(b)])
        icao, cs = ident()
        nacp, nacv = cats[int(rng.integers(len(cats)))]
        plans.append(_Plan(icao, cs, KINEMATIC_TYPES[int(rng.integers(len(KINEMATIC_TYPES)))],
                           "arrival", float(-300 + 510 * j + rng.integers(-60, 61)),
                           (tuple(entry), tuple(join), tuple(thr27)), 8000.0, 250.0, nacp, nacv))
    liftoff = thr27 + 1800.0 * along
    turn_at = thr09 + 2.0 * NM * along
    for j, exit_deg in enumerate((200.0, 235.0, 300.0, 330.0, 5.0, 250.0)):
        b = np.radians(exit_deg + rng.uniform(-8.0, 8.0))
        exit_pt = 40.5 * NM * np.array([np.sin(b), np.cos(b)])
        icao, cs = ident()
        nacp, nacv = cats[int(rng.integers(len(cats)))]
        t_lift = float(150 + 600 * j + rng.integers(-60, 61))
        if abs(t_lift - TARGET_LIFTOFF_S) < 120.0:
            t_lift += 240.0
        plans.append(_Plan(icao, cs, KINEMATIC_TYPES[int(rng.integers(len(KINEMATIC_TYPES)))],
                           "departure", t_lift, (tuple(liftoff), tuple(turn_at), tuple(exit_pt)),
                           0.0, 160.0, nacp, nacv))
    return plans


def _target(typecode: str, mass_kg: float, eta: float, noise: str, rng: np.random.Generator,
            origin: tuple[float, float], seed: int) -> pd.DataFrame:
    """The target departure, flown by ``simulate_climb`` from lift-off (1 Hz).

    Take-off configuration (take-off thrust, 10° flaps, 160 kt CAS held) for
    :data:`TARGET_TAKEOFF_S`, then the clean climb at 2,500 ft/min for :data:`TARGET_CLIMB_S`.
    """
    del rng  # the target's noise comes from simulate_climb's own seeds
    thr27, _, hdg = _runway()
    along = np.array([np.sin(np.radians(hdg)), np.cos(np.radians(hdg))])
    liftoff = thr27 + 1800.0 * along
    lift_lat, lift_lon, _ = from_enu(float(liftoff[0]), float(liftoff[1]), 0.0, *origin)
    t_lift = TARGET_LIFTOFF_S
    lead = simulate_climb(
        typecode, mass_kg, eta, seed=seed, duration_s=TARGET_TAKEOFF_S - 1, start_alt_ft=0.0,
        start_tas_kt=160.0, hold="speed", takeoff=True, flap_deg=10.0,
        origin=(float(lift_lat), float(lift_lon)),
        wind=lambda t, z: _floats(truth_uv(t_lift + t, z / FT)),
        t_start=T0 + t_lift, noise=noise, heading_deg=hdg, icao24=TARGET_ICAO24,
        callsign=TARGET_CALLSIGN)
    end = lead.attrs["end_state"]
    hand_lat, hand_lon, _ = from_enu(end["x_m"], end["y_m"], 0.0, float(lift_lat),
                                     float(lift_lon))
    t_hand = t_lift + TARGET_TAKEOFF_S
    climb = simulate_climb(
        typecode, mass_kg, eta, seed=seed + 1, duration_s=TARGET_CLIMB_S,
        start_alt_ft=end["z_m"] / FT, start_tas_kt=end["tas_ms"] / KT, climb_rate_fpm=2000.0,
        origin=(float(hand_lat), float(hand_lon)),
        wind=lambda t, z: _floats(truth_uv(t_hand + t, z / FT)),
        t_start=T0 + t_hand, noise=noise, heading_deg=hdg, icao24=TARGET_ICAO24,
        callsign=TARGET_CALLSIGN)
    out = pd.concat([lead, climb], ignore_index=True)
    out["typecode"] = climb["typecode"].iloc[0]
    out["mass"], out["thrust_setting"] = mass_kg, eta
    return out


def simulate_tma(seed: int = 0, origin: tuple[float, float] = SCHIPHOL_ARP,
                 duration_s: int = 3600, target_type: str = "B737", mass_kg: float = 60000.0,
                 eta: float = 0.96, noise: str = "n2", every_s: int = REPORT_EVERY_S,
                 wind_noise: tuple[float, float] = (WIND_SPEED_SIGMA_MS, WIND_DIRECTION_SIGMA_DEG),
                 ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The terminal-area hour of the module docstring: (reports, truth profile).

    ``wind_noise``: the kinematic aircraft's wind σ, speed (m/s) and direction (deg).

    Reports are cut to [T0, T0 + duration_s], sorted by time then icao24, rounded (ROUND).
    The target's ``target_type``/``mass_kg``/``eta``/``noise`` go to ``simulate_climb``
    (ParameterError when out of range). The same arguments give an identical frame.
    """
    if duration_s < 60:
        raise ParameterError(f"the scenario needs at least 60 s, got {duration_s}")
    if every_s < 1:
        raise ParameterError(f"report interval must be at least 1 s, got {every_s}")
    key = str(noise).lower()
    if key not in NOISE_MODELS:
        raise ParameterError(f"unknown noise model '{noise}'; choose " + ", ".join(NOISE_MODELS))
    rng = np.random.default_rng(seed)
    parts = []
    for plan in _plans(rng):
        truth = _fly(plan, float(duration_s))
        truth = truth[truth["t"] >= 0.0]
        if len(truth) > every_s:
            parts.append(_reports(plan, truth, rng, origin, every_s, None, wind_noise))
    parts.append(_target(target_type, mass_kg, eta, key, rng, origin, seed))
    frame = pd.concat(parts, ignore_index=True)
    frame = frame[frame["timestamp"] <= T0 + duration_s]
    for col, nd in ROUND.items():
        frame[col] = frame[col].round(nd)
    for col in ("track", "heading", "wind_direction"):
        frame[col] = frame[col] % 360.0
    frame = frame.sort_values(["timestamp", "icao24"], kind="mergesort").reset_index(drop=True)
    return frame, truth_profile(duration_s)


def write_tma(out: str | Path, truth_out: str | Path | None = None, **kwargs: object
              ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Simulate (``simulate_tma(**kwargs)``) and write both CSV files."""
    out = Path(out)
    truth_out = Path(truth_out) if truth_out is not None else truth_path(out)
    frame, truth = simulate_tma(**kwargs)  # type: ignore[arg-type]
    for df, path in ((frame, out), (truth, truth_out)):
        with open_output(path, "--out", newline="") as f:
            df.to_csv(f, index=False, float_format="%.10g")
    return frame, truth
