"""A straight climb with a known mass and thrust setting, in the project CSV schema (1 Hz).

The truth is flown with openap's own physics, not with the filter's tables, so that a
simulated flight can reveal the filter's model error:

- thrust η · ``openap.Thrust(ac).climb(tas, alt, roc, dT)`` at the aircraft's actual climb
  rate and temperature (or ``Thrust.takeoff`` right after lift-off), an openap call per second;
- drag ``openap.Drag(ac).clean`` (or ``nonclean`` with flaps and gear) with lift m g cos γ. The
  altitude is barometric (pressure altitude); on a day ISA + dT the density is
  p_ISA / (R T), which openap's own dT convention does not give (it keeps the sea-level
  density), so openap's drag is called at dT = 0 with the TAS scaled by √(T_ISA / T): the same
  dynamic pressure and lift coefficient, hence openap's drag at the real density;
- point-mass equation of motion m dv/dt = η T − D − m g v_z / v (eq. 21 with openap's forces).

Two ways to fly it (``hold``):

- ``"climb_rate"`` (the paper's V.A, the default): v_z held at ``climb_rate_fpm``, the
  airspeed follows from the equation of motion;
- ``"speed"``: the calibrated airspeed held as pilots do (CAS of the start), so the TAS grows
  with altitude and the climb rate follows from the energy balance
  v_z = (η T − D) v / (m (g + v dv/dz)).

Mass is constant by default (as eq. 13; ``fuel_burn`` lets it fall by openap's fuel flow).
``dT_k``
sets the day's temperature: ISA + dT; ``temperature_column`` writes the static air temperature
(°C) the filter may use. Wind: constant (east, north) m/s or a function of (t_s, z_m).

Noise: the observables get independent Gaussian noise of the chosen model's σ (eq. 28):
position east/north (σ_x, σ_y), altitude (σ_z), ground velocity east/north (σ_vg), vertical
rate (σ_vz), wind (σ_vw). The wind noise is put on the air vector (tas, heading) so that
ground − air, the way a loader derives the wind, carries exactly n_vw; ``wind_speed`` and
``wind_direction`` (FROM) report that same noisy wind. ``nacp``/``nacv`` are Table III's for the
model (NaN with ``nac=False``). Truth columns: ``mass`` (kg) and ``thrust_setting``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from core.errors import ParameterError
from core.geo import from_enu
from core.mass.dynamics import eta_min
from core.mass.noise import NOISE_MODELS, TABLE_III
from core.mass.performance import isa_temperature, performance
from core.mass.settings import REDUCED_TAKEOFF_FLOOR
from core.units import FPM, FT, G0, KT

WindFunction = Callable[[float, float], tuple[float, float]]  # (t_s, z_m) -> east, north m/s
T_START = 1_500_000_000.0  # s, unix time of the first report
HOLDS = ("climb_rate", "speed")


class OpenapPhysics:
    """openap's thrust and drag for one type, at pressure altitude and ISA + dT (docstring)."""

    def __init__(self, typecode: str, flap_deg: float = 0.0, gear_down: bool = False,
                 takeoff: bool = False, wing_area_m2: float | None = None) -> None:
        import openap

        self.thrust = openap.Thrust(typecode.lower())
        self.drag = openap.Drag(typecode.lower())
        self.flap_deg, self.gear_down, self.takeoff = flap_deg, gear_down, takeoff
        if wing_area_m2 is not None:  # a variant's wing, same span: k = S / (π e b²) ∝ S
            ac = self.drag.aircraft
            ratio = wing_area_m2 / float(ac["wing"]["area"])
            self.drag.aircraft = {**ac, "wing": {**ac["wing"], "area": wing_area_m2}}
            self.drag.polar = {**self.drag.polar, "clean": {
                **self.drag.polar["clean"], "k": self.drag.polar["clean"]["k"] * ratio}}

    def max_thrust(self, tas_ms: float, z_m: float, vz_ms: float, dT_k: float) -> float:
        if self.takeoff:
            return float(self.thrust.takeoff(tas=tas_ms / KT, alt=z_m / FT, dT=dT_k))
        return float(self.thrust.climb(tas=tas_ms / KT, alt=z_m / FT, roc=vz_ms / FPM,
                                       dT=dT_k))

    def drag_force(self, mass_kg: float, tas_ms: float, z_m: float, vz_ms: float,
                   dT_k: float) -> float:
        t_isa = float(isa_temperature(z_m))
        scale = np.sqrt(t_isa / (t_isa + dT_k))  # same q S at ISA density (docstring)
        tas_kt, vs_fpm = tas_ms * scale / KT, vz_ms * scale / FPM
        if self.flap_deg or self.gear_down:
            return float(self.drag.nonclean(mass=mass_kg, tas=tas_kt, alt=z_m / FT,
                                            flap_angle=self.flap_deg, vs=vs_fpm,
                                            landing_gear=self.gear_down))
        return float(self.drag.clean(mass=mass_kg, tas=tas_kt, alt=z_m / FT, vs=vs_fpm))


def tas_from_cas(cas_ms: float, z_m: float, dT_k: float) -> float:
    """TAS (m/s) of a CAS at pressure altitude ``z_m`` on a day ISA + dT.

    CAS → Mach depends on the pressure only; TAS = M a(T), so it is the ISA TAS times
    √(T / T_ISA).
    """
    import openap

    t_isa = float(isa_temperature(z_m))
    return float(openap.aero.cas2tas(cas_ms, z_m)) * np.sqrt((t_isa + dT_k) / t_isa)


def simulate_climb(typecode: str, mass_kg: float, eta: float, noise: str = "n2", seed: int = 0,
                   duration_s: int = 120, start_alt_ft: float = 6000.0,
                   start_tas_kt: float = 270.0, climb_rate_fpm: float = 2500.0,
                   heading_deg: float = 90.0, origin: tuple[float, float] = (52.3, 4.76),
                   wind: WindFunction | tuple[float, float] = (0.0, 0.0),
                   icao24: str = "5ab737", callsign: str = "SIM001",
                   t_start: float = T_START, noise_scale: float = 1.0, *,
                   hold: str = "climb_rate", dT_k: float = 0.0,
                   temperature_column: bool = False, nac: bool = True, flap_deg: float = 0.0,
                   gear_down: bool = False, takeoff: bool = False,
                   thrust_factor: float = 1.0, fuel_burn: bool = False,
                   wing_area_m2: float | None = None) -> pd.DataFrame:
    """Simulate a straight climb (module docstring); one row per second, ``duration_s + 1``.

    ``wind`` is (east, north) in m/s or a function of (t_s, z_m). ``noise_scale`` multiplies
    every σ of the noise model (0.25: the Σn1/4² of the paper's V.C; 0: no noise).
    ``thrust_factor`` τ makes
    the engines deliver τ times openap's thrust: a thrust-model error on purpose (the file's
    ``thrust_setting`` stays η). ``fuel_burn``: the mass falls by openap's
    ``FuelFlow.at_thrust`` of the thrust delivered (the ``mass`` column then varies per row).
    ``wing_area_m2``: fly a variant of the type with this wing area and openap's span (its
    induced-drag factor k scaled by the area, k = S/(π e b²)), e.g. the Model 550 Citation II's
    30.0 m² where openap's C550 has the S550's 31.83: a drag-model error on purpose.
    ``frame.attrs["end_state"]``: the true state one second after the last row (x_m, y_m from
    the origin, z_m, tas_ms, vz_ms, mass_kg), to fly on from. Raises ParameterError for a
    mass outside [OEW, MTOW], η outside [η_min(m), 1] (eq. 27; with ``takeoff`` [0.75, 1], a
    reduced or derated take-off), an unknown noise model or hold.
    """
    perf = performance(typecode)
    if not perf.oew_kg <= mass_kg <= perf.mtow_kg:
        raise ParameterError(f"mass {mass_kg:g} kg outside [OEW, MTOW] = [{perf.oew_kg:g}, "
                             f"{perf.mtow_kg:g}] kg of {perf.typecode}")
    low = REDUCED_TAKEOFF_FLOOR if takeoff else float(eta_min(np.float64(mass_kg), perf))
    if not low - 1e-9 <= eta <= 1.0:
        rule = "reduced take-off thrust" if takeoff else f"eq. 27 at {mass_kg:g} kg"
        raise ParameterError(f"thrust setting {eta:g} outside [{low:.3f}, 1] ({rule})")
    key = str(noise).lower()
    if key not in NOISE_MODELS:
        raise ParameterError(f"unknown noise model '{noise}'; choose " + ", ".join(NOISE_MODELS))
    if hold not in HOLDS:
        raise ParameterError(f"unknown hold '{hold}'; choose " + ", ".join(HOLDS))
    if duration_s < 1:
        raise ParameterError(f"duration must be at least 1 s, got {duration_s}")
    wind_at = wind if callable(wind) else (lambda _t, _z, w=wind: (float(w[0]), float(w[1])))
    if wing_area_m2 is not None and not 0.5 * perf.wing_area_m2 <= wing_area_m2 \
            <= 2.0 * perf.wing_area_m2:
        raise ParameterError(f"wing area {wing_area_m2:g} m² is not a variant of the "
                             f"{perf.typecode}'s {perf.wing_area_m2:g} m² (half to twice)")
    physics = OpenapPhysics(perf.typecode, flap_deg, gear_down, takeoff, wing_area_m2)
    eta_true = eta * thrust_factor
    fuel_flow = None
    if fuel_burn:
        import openap

        fuel_flow = openap.FuelFlow(perf.typecode.lower())
    n = int(duration_s) + 1
    masses = np.empty(n)
    psi = np.radians(heading_deg)
    z, va = start_alt_ft * FT, start_tas_kt * KT  # pressure altitude, horizontal TAS
    vz = climb_rate_fpm * FPM
    x = y = 0.0
    cas = 0.0  # CAS held (hold "speed")
    if hold == "speed":
        import openap

        t_isa = float(isa_temperature(z))
        cas = float(openap.aero.tas2cas(va * np.sqrt(t_isa / (t_isa + dT_k)), z))
    truth = np.empty((n, 8))
    for k in range(n):  # one aircraft, 1 Hz: a loop over time steps, not particles
        wx, wy = wind_at(float(k), z)
        if hold == "speed":
            va = tas_from_cas(cas, z, dT_k)
            dvdz = (tas_from_cas(cas, z + 50.0, dT_k) - tas_from_cas(cas, z - 50.0, dT_k)) / 100.0
            for _ in range(4):  # the thrust depends a little on v_z: fixed point
                v = float(np.hypot(va, vz))
                excess = eta_true * physics.max_thrust(v, z, vz, dT_k) - physics.drag_force(
                    mass_kg, v, z, vz, dT_k)
                vz = excess * v / (mass_kg * (G0 + v * dvdz))
        truth[k] = [x, y, z, va * np.sin(psi), va * np.cos(psi), vz, wx, wy]
        masses[k] = mass_kg
        v = float(np.hypot(va, vz))
        if fuel_flow is not None:
            mass_kg -= float(fuel_flow.at_thrust(eta_true * physics.max_thrust(v, z, vz, dT_k)))
        x += (va * np.sin(psi) + wx)
        y += (va * np.cos(psi) + wy)
        if hold == "climb_rate":  # eq. 21 with openap's forces
            a = ((eta_true * physics.max_thrust(v, z, vz, dT_k)
                  - physics.drag_force(mass_kg, v, z, vz, dT_k)) / mass_kg - G0 * vz / v)
            va += a
        z += vz
    end_state = {"x_m": x, "y_m": y, "z_m": z, "tas_ms": va, "vz_ms": vz, "mass_kg": mass_kg}
    model = NOISE_MODELS[key]
    rng = np.random.default_rng(seed)
    if not (np.isfinite(noise_scale) and noise_scale >= 0):
        raise ParameterError(f"noise scale must be a number >= 0, got {noise_scale}")
    sig = model.sigmas * noise_scale
    noisy = {name: truth[:, j] + sig[j] * rng.standard_normal(n) for j, name in
             enumerate(("x", "y", "z", "vgx", "vgy", "vz", "vwx", "vwy"))}
    noisy["vgx"] = truth[:, 3] + truth[:, 6] + sig[3] * rng.standard_normal(n)
    noisy["vgy"] = truth[:, 4] + truth[:, 7] + sig[4] * rng.standard_normal(n)
    air_x, air_y = noisy["vgx"] - noisy["vwx"], noisy["vgy"] - noisy["vwy"]
    lat, lon, _ = from_enu(noisy["x"], noisy["y"], noisy["z"], *origin)
    nacp, nacv = TABLE_III[key] if nac else (np.nan, np.nan)
    out = pd.DataFrame({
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
        "mass": masses,
        "thrust_setting": eta,
    })
    if temperature_column:
        out["temperature"] = isa_temperature(truth[:, 2]) + dT_k - 273.15  # °C
    out.attrs["end_state"] = end_state  # true state one second after the last row
    return out
