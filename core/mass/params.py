"""The particle filter's parameter types: :class:`FilterParams` (everything a run depends on
besides the observations and the seed), :class:`Observation` (y_t of eq. 12 / 37) and the
particles' float type. The filter (``core.mass.filter``), its kernel and its compiled step
import them from here, so the types depend on nothing of the filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.mass.dynamics import TABLE_IV, ARParams, Conditions
from core.mass.noise import NoiseModel
from core.mass.performance import Performance
from core.mass.settings import PAPER_KERNEL_MASS_FRACTION, MassSettings

DTYPE = np.float32  # particles are float32 (core.mass.filter)
_DEFAULTS = MassSettings()
ETA_ALLOWANCE_SIGMAS = 2.5  # effective η may reach 1 + 2.5 σ_T


@dataclass(frozen=True)
class Observation:
    """y_t of eq. 12 / 37 in the local frame (m, m/s); NaN where not observed."""

    t: float  # s
    x_m: float
    y_m: float
    z_m: float
    vgx_ms: float
    vgy_ms: float
    vz_ms: float
    vwx_ms: float
    vwy_ms: float
    extra_var: tuple[float, ...] = (0.0,) * 8  # added to Σ_n's diagonal, same order
    dT_k: float = 0.0  # temperature deviation from ISA (K) at this second: density, thrust

    @property
    def vector(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.z_m, self.vgx_ms, self.vgy_ms, self.vz_ms,
                         self.vwx_ms, self.vwy_ms])


@dataclass(frozen=True)
class FilterParams:
    """Everything a run depends on besides the observations and the seed.

    The user's choices and their defaults come from :class:`core.mass.settings.MassSettings`
    (:meth:`from_settings`); ``perf``, ``noise`` and ``ar`` come from the flight.
    """

    perf: Performance
    noise: NoiseModel
    particles: int = _DEFAULTS.particles
    resampling: str = _DEFAULTS.resampling
    ar: ARParams = TABLE_IV
    sigma_kernel_mass_kg: float | None = _DEFAULTS.sigma_kernel_mass_kg  # kg; None: eq. 40
    sigma_kernel_eta: float = _DEFAULTS.sigma_kernel_eta  # eq. 40
    sigma_kernel_psi_deg: float = _DEFAULTS.sigma_kernel_psi_deg  # eq. 40
    display_max: int = _DEFAULTS.display_max
    resample_below: float = _DEFAULTS.resample_below  # resample when ESS < this · N; ≥ 1: always
    kernel: str = _DEFAULTS.kernel  # "paper": eq. 40 random walk; "liu-west": (docstring)
    liu_west_delta: float = _DEFAULTS.liu_west_delta  # discount δ of Liu–West (docstring)
    thrust_error: float = _DEFAULTS.thrust_error  # σ_T: relative error of the thrust model
    flap_deg: float = 0.0  # flap angle of the segment (drag polar, openap nonclean)
    gear_down: bool = False
    takeoff_thrust: bool = False  # take-off thrust table instead of the climb table
    takeoff_eta_floor: float | None = _DEFAULTS.takeoff_eta_floor  # η_TO (docstring)
    compiled: bool = True  # the compiled step (core.mass.fused) when numba is installed

    @classmethod
    def from_settings(cls, settings: MassSettings, perf: Performance, noise: NoiseModel,
                      ar: ARParams = TABLE_IV) -> FilterParams:
        """The parameters of a run under ``settings`` for this aircraft and noise model."""
        return cls(perf=perf, noise=noise, particles=int(settings.particles),
                   resampling=settings.resampling, ar=ar,
                   sigma_kernel_mass_kg=settings.sigma_kernel_mass_kg,
                   sigma_kernel_eta=settings.sigma_kernel_eta,
                   sigma_kernel_psi_deg=settings.sigma_kernel_psi_deg,
                   display_max=settings.display_max, resample_below=settings.resample_below,
                   kernel=settings.kernel, liu_west_delta=settings.liu_west_delta,
                   thrust_error=settings.thrust_error,
                   takeoff_eta_floor=settings.takeoff_eta_floor)

    def eta_band(self, widened: bool = True) -> tuple[float, float, float]:
        """(f, upper, s) of η's bounds, the lowest f (1 − s (m_max − m)/(m_max − m_min)):
        eq. 27 (s = 0.2) or η_TO on a derated take-off (s = 0), widened by 2.5 σ_T."""
        widen = ETA_ALLOWANCE_SIGMAS * self.thrust_error if widened else 0.0
        derated = self.takeoff_thrust and self.thrust_error > 0 and self.takeoff_eta_floor
        floor, slope = (float(self.takeoff_eta_floor or 0.0), 0.0) if derated else (1.0, 0.2)
        return floor * (1.0 - widen), 1.0 + widen, slope

    def eta_bounds(self, mass_kg: np.ndarray, widened: bool = True
                   ) -> tuple[np.ndarray, float]:
        """(lowest, highest) effective η a mass allows (:meth:`eta_band`)."""
        f, high, s = self.eta_band(widened)
        perf = self.perf
        return f * (1.0 - s * (perf.mtow_kg - np.asarray(mass_kg))
                    / (perf.mtow_kg - perf.oew_kg)), high

    def conditions(self, obs: Observation) -> Conditions:
        """Temperature and configuration the process model takes at ``obs`` (dynamics)."""
        polar = (self.perf.polar(self.flap_deg, self.gear_down)
                 if self.flap_deg or self.gear_down else None)
        return Conditions(dT_k=obs.dT_k, polar=polar, takeoff=self.takeoff_thrust)

    def resamples(self, ess: float) -> bool:
        return self.resample_below >= 1.0 or ess < self.resample_below * self.particles

    @property
    def kernel_m(self) -> float:
        """σ of the paper kernel on the mass, kg (eq. 40, IV-A unless set)."""
        if self.sigma_kernel_mass_kg is not None:
            return self.sigma_kernel_mass_kg
        return PAPER_KERNEL_MASS_FRACTION * (self.perf.mtow_kg - self.perf.oew_kg)
