"""Point-mass climb dynamics of Sun et al. (eq. 13–26), as pure vectorised functions.

The particle filter's process model (one array element per particle). The simulator
(``simulate.py``) does not use it: it flies openap's own thrust and drag, so that a simulated
flight can reveal the error of these tables.

Symbols (SI units; x east, y north, z up):

======== ========= ============================================================
state    unit      meaning (eq. 10–11)
======== ========= ============================================================
mass_kg  kg        m, aircraft mass
eta      -         η, thrust setting (fraction of max climb thrust)
x_m      m         east position
y_m      m         north position
z_m      m         altitude
vax_ms   m/s       east component of the (horizontal) true airspeed vector
vay_ms   m/s       north component of the true airspeed vector
vz_ms    m/s       vertical rate
vwx_ms   m/s       east wind (direction it blows TOWARD)
vwy_ms   m/s       north wind
======== ========= ============================================================

Eq. 20–22 in vector form: the horizontal acceleration a points along the airspeed vector, i.e.
along heading ψ = atan2(v_ax, v_ay), so (a_x, a_y) = a · (v_ax, v_ay)/|v_a| without any trig.

AR(1) noise for a step of ``dt`` seconds (eq. 18–19 are written for dt = 1 s, the paper's
1 Hz): χ_t = α^dt χ_{t−1} + σ √dt ε. At dt = 1 this is exactly eq. 18–19.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from core.mass.density32 import particle_density
from core.mass.performance import DragPolar, Performance, air_density
from core.units import G0

STATE_FIELDS = ("mass_kg", "eta", "x_m", "y_m", "z_m", "vax_ms", "vay_ms", "vz_ms",
                "vwx_ms", "vwy_ms")


@dataclass(frozen=True)
class PointMassState:
    """The ten states of eq. 10–11 as named arrays of equal length (table in module doc)."""

    mass_kg: np.ndarray
    eta: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    vax_ms: np.ndarray
    vay_ms: np.ndarray
    vz_ms: np.ndarray
    vwx_ms: np.ndarray
    vwy_ms: np.ndarray

    def __len__(self) -> int:
        return int(np.asarray(self.mass_kg).size)

    def take(self, index: np.ndarray) -> PointMassState:
        """Particles ``index`` (e.g. the ancestors of a resampling), as new arrays."""
        return PointMassState(**{f: np.take(getattr(self, f), index) for f in STATE_FIELDS})

    def replace(self, **arrays: np.ndarray) -> PointMassState:
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(arrays)
        return PointMassState(**values)


@dataclass(frozen=True)
class ARParams:
    """AR(1) models of eq. 18–19: χ_t = α χ_{t−1} + ε, ε ~ N(0, σ²) (σ in m/s per step)."""

    alpha_vz: float = 0.9989  # Table IV
    sigma_vz: float = 0.3687
    alpha_wx: float = 1.0005
    sigma_wx: float = 0.2004
    alpha_wy: float = 1.0009
    sigma_wy: float = 0.2084


TABLE_IV = ARParams()


def fit_ar1(series: np.ndarray) -> tuple[float, float]:
    """Least-squares AR(1) without bias on a 1 Hz series, eq. 30: (α, σ).

    NaNs split nothing: pairs with a NaN on either side are left out.
    """
    chi = np.asarray(series, dtype=np.float64)
    prev, curr = chi[:-1], chi[1:]
    ok = np.isfinite(prev) & np.isfinite(curr)
    prev, curr = prev[ok], curr[ok]
    if prev.size < 3 or float(np.dot(prev, prev)) == 0.0:
        raise ValueError("AR(1) fit needs at least 3 consecutive non-zero samples")
    alpha = float(np.dot(prev, curr) / np.dot(prev, prev))  # eq. 30
    sigma = float(np.sqrt(np.var(curr - alpha * prev)))  # eq. 30
    return alpha, sigma


def fit_ar_params(vz_ms: np.ndarray, vwx_ms: np.ndarray, vwy_ms: np.ndarray,
                  default: ARParams = TABLE_IV) -> ARParams:
    """Fit eq. 30 on one flight's observed vertical rate and wind (1 Hz).

    A series that cannot be fitted (too short, all NaN, all zero as in a calm simulation) keeps
    Table IV's value. σ is floored at 1 % of Table IV's so the AR noise never vanishes.
    """
    out = {}
    for name, series in (("vz", vz_ms), ("wx", vwx_ms), ("wy", vwy_ms)):
        a0, s0 = getattr(default, f"alpha_{name}"), getattr(default, f"sigma_{name}")
        try:
            alpha, sigma = fit_ar1(series)
        except ValueError:
            alpha, sigma = a0, s0
        out[f"alpha_{name}"], out[f"sigma_{name}"] = alpha, max(sigma, 0.01 * s0)
    return ARParams(**out)


@dataclass(frozen=True)
class Conditions:
    """What the point-mass model takes from outside the state at one step.

    ``dT_k``: temperature deviation from ISA (K) of the observation, the same for every
    particle (density, eq. 24, and the thrust table); ``polar``: drag polar of the segment's
    configuration (None: clean); ``takeoff``: take-off instead of climb thrust (the segment
    right after lift-off).
    """

    dT_k: float = 0.0
    polar: DragPolar | None = None
    takeoff: bool = False


CLEAN_ISA = Conditions()


def acceleration(state: PointMassState, perf: Performance,
                 cond: Conditions = CLEAN_ISA) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal acceleration (a_x, a_y) in m/s², eq. 20–26 (in-place arithmetic, for speed).

    The thrust is read at the particle's own altitude, airspeed and vertical rate (openap's
    climb thrust, ``performance.py``); density and thrust at the conditions' temperature.
    """
    polar = cond.polar or DragPolar(perf.cd0, perf.k)
    m, z = state.mass_kg, state.z_m
    vax, vay, vz = state.vax_ms, state.vay_ms, state.vz_ms
    dtype = np.asarray(z).dtype.type
    va2 = vax * vax
    tmp = vay * vay
    va2 += tmp
    np.multiply(vz, vz, out=tmp)
    tmp += va2  # v², eq. 26
    # float32 particles: the arithmetic density the compiled pass computes too (same bits)
    qs = particle_density(z, cond.dT_k) if dtype is np.float32 else air_density(z, cond.dT_k)
    qs *= dtype(0.5 * perf.wing_area_m2)
    qs *= tmp  # ½ ρ v² S
    v = np.sqrt(tmp, out=tmp)  # eq. 26
    # stands in for eq. 23 (see performance.py)
    thrust = perf.climb_thrust(z, v, vz, cond.dT_k, takeoff=cond.takeoff)
    thrust *= state.eta
    lift = m * dtype(G0)  # eq. 25
    np.square(lift, out=lift)
    lift *= dtype(polar.k)
    lift /= qs  # induced drag k L² / (½ ρ v² S)
    qs *= dtype(polar.cd0)
    qs += lift  # D, eq. 24
    thrust -= qs
    thrust /= m
    np.divide(vz, v, out=tmp)
    tmp *= dtype(G0)
    thrust -= tmp  # a, eq. 21
    np.sqrt(va2, out=va2)
    thrust /= va2  # eq. 20, 22: a along ψ = atan2(v_ax, v_ay), as a/|v_a| · v_a
    return thrust * vax, thrust * vay


def advance(state: PointMassState, perf: Performance, dt: float,
            cond: Conditions = CLEAN_ISA) -> PointMassState:
    """Deterministic part of one step: eq. 13–17 (m, η constant; s, z, v_a integrated).

    Keeps v_z and the wind as they are (the AR(1) models, eq. 18–19, are :func:`ar1_step`).
    """
    dtype = np.asarray(state.z_m).dtype.type
    dt_ = dtype(dt)
    ax, ay = acceleration(state, perf, cond)
    return state.replace(
        x_m=state.x_m + (state.vax_ms + state.vwx_ms) * dt_,  # eq. 15
        y_m=state.y_m + (state.vay_ms + state.vwy_ms) * dt_,  # eq. 15
        z_m=state.z_m + state.vz_ms * dt_,  # eq. 16
        vax_ms=state.vax_ms + ax * dt_,  # eq. 17
        vay_ms=state.vay_ms + ay * dt_,  # eq. 17
    )


def ar1_step(state: PointMassState, ar: ARParams, dt: float,
             eps_vz: np.ndarray | None, eps_wx: np.ndarray | None,
             eps_wy: np.ndarray | None) -> PointMassState:
    """Eq. 18–19 on v_z and the wind, with standard-normal draws ``eps_*`` (None: no noise)."""
    dtype = np.asarray(state.vz_ms).dtype.type
    root = np.sqrt(dt)

    def ar1(chi: np.ndarray, alpha: float, sigma: float, eps: np.ndarray | None) -> np.ndarray:
        new = chi * dtype(alpha ** dt)
        if eps is not None:
            new += dtype(sigma * root) * eps
        return new

    return state.replace(
        vz_ms=ar1(state.vz_ms, ar.alpha_vz, ar.sigma_vz, eps_vz),  # eq. 18
        vwx_ms=ar1(state.vwx_ms, ar.alpha_wx, ar.sigma_wx, eps_wx),  # eq. 19
        vwy_ms=ar1(state.vwy_ms, ar.alpha_wy, ar.sigma_wy, eps_wy),  # eq. 19
    )


def propagate(state: PointMassState, perf: Performance, ar: ARParams, dt: float,
              eps_vz: np.ndarray | None = None, eps_wx: np.ndarray | None = None,
              eps_wy: np.ndarray | None = None,
              cond: Conditions = CLEAN_ISA) -> PointMassState:
    """One full process step x_t = f(x_{t−1}) + ν (eq. 13–19 with eq. 20–26)."""
    moved = advance(state, perf, dt, cond)
    # eq. 18–19 take v_z and the wind at t−1: advance() left them unchanged
    return ar1_step(moved, ar, dt, eps_vz, eps_wx, eps_wy)


def eta_min(mass_kg: np.ndarray | float, perf: Performance) -> np.ndarray:
    """Lowest thrust setting a mass allows, eq. 27: 1 − 0.2 (m_max − m)/(m_max − m_min)."""
    return 1.0 - 0.20 * (perf.mtow_kg - np.asarray(mass_kg)) / (perf.mtow_kg - perf.oew_kg)  # 27


def ridge_eta(masses_kg: np.ndarray, perf: Performance, z_m: float, v_ms: float,
              vz_ms: float, accel_ms2: float, cond: Conditions = CLEAN_ISA) -> np.ndarray:
    """The m–η ridge: the effective η with which each mass flies the acceleration ``accel_ms2``
    at one state (eq. 21 solved for η): η = (m (a + g v_z / v) + D(m)) / T.

    Every (m, η) on it climbs alike at that moment; the particle cloud lies along it.
    """
    m = np.asarray(masses_kg, dtype=np.float64)
    polar = cond.polar or DragPolar(perf.cd0, perf.k)
    qs = 0.5 * float(air_density(np.array([z_m]), cond.dT_k)[0]) * v_ms ** 2 \
        * perf.wing_area_m2
    drag = qs * polar.cd0 + polar.k * (m * G0) ** 2 / qs  # eq. 24–25
    thrust = float(perf.climb_thrust(np.array([z_m]), np.array([v_ms]), vz_ms, cond.dT_k,
                                     takeoff=cond.takeoff)[0])
    return (m * (accel_ms2 + G0 * vz_ms / v_ms) + drag) / thrust  # eq. 21


def ridge_of_cloud(p: PointMassState, weights: np.ndarray, perf: Performance,
                   cond: Conditions = CLEAN_ISA, n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """The m–η ridge through a cloud's weighted mean: (masses OEW…MTOW, η of each).

    The acceleration is eq. 21's at the mean particle; every point of the ridge flies it.
    """
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum()

    def mean(a: np.ndarray) -> float:
        return float(np.dot(w, np.asarray(a, dtype=np.float64)))

    one = {f: np.array([mean(getattr(p, f))]) for f in STATE_FIELDS}
    centre = PointMassState(**one)
    ax, ay = acceleration(centre, perf, cond)
    va = float(np.hypot(one["vax_ms"][0], one["vay_ms"][0]))
    a = float((ax[0] * one["vax_ms"][0] + ay[0] * one["vay_ms"][0]) / max(va, 1e-6))
    v = float(np.hypot(va, one["vz_ms"][0]))
    masses = np.linspace(perf.oew_kg, perf.mtow_kg, n)
    return masses, ridge_eta(masses, perf, float(one["z_m"][0]), v, float(one["vz_ms"][0]), a,
                             cond)
