"""The mass filter's settings: the one place their defaults and their checks live.

:class:`MassSettings` is what a user chooses (command line, GUI, script); the particle filter's
:class:`core.mass.filter.FilterParams` takes its defaults from here, adding what comes from the
flight (performance table, noise model chosen by ``auto``, AR parameters).

Bad values raise :class:`core.errors.ParameterError` (a ``ValueError``) with one line that names
the setting, the value and what is allowed.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from core.errors import ParameterError
from core.limits import LIMITS, check_fields
from core.mass.answer import ANSWERS
from core.mass.noise import NOISE_MODELS
from core.resampling import RESAMPLERS

KERNELS = ("paper", "liu-west")
NOISE_CHOICES = ("auto", *NOISE_MODELS, "evidence")
MIN_PARTICLES = 2
PAPER_KERNEL_MASS_FRACTION = 0.004  # σ_m = 0.004 (MTOW − OEW), eq. 40, IV-A
PAPER_KERNEL_ETA = 0.004 * 0.15  # σ_η, eq. 40
PAPER_KERNEL_HEADING_DEG = 1.0  # σ_ψ, eq. 40
THRUST_ERROR = 0.10  # σ_T default: relative error of openap's thrust (docs/models/mass.md,
# measured)
MAX_THRUST_ERROR = LIMITS["thrust_error"].hi
REDUCED_TAKEOFF_FLOOR = 0.75  # reduced take-off thrust ≥ 75 % of rated (AC 25-13, AMC 25-13)
SEGMENT_CHOICES = ("auto", "takeoff", "longest", "whole")
DEFAULT_SEGMENT_CHOICE = "auto"  # take-off segment when seen from lift-off, else longest


@dataclass(frozen=True)
class MassSettings:
    """What a user can change in the mass/thrust particle filter (defaults: the project's).

    - ``noise_model``: ``auto`` (from NACp/NACv, ``core.mass.noise``), n1..n4 (eq. 28) or
      ``evidence`` (n1–n4 all run, the highest log evidence kept: ``core.mass.estimate``).
    - ``kernel``: ``liu-west`` (a documented deviation, ``core.mass.filter``) or ``paper``.
    - ``sigma_kernel_mass_kg``: σ of the paper kernel's random walk on the mass, kg; None: the
      paper's 0.004 (MTOW − OEW). Also sets the floor of the Liu–West covariance (σ²/100).
    - ``sigma_kernel_eta``, ``sigma_kernel_psi_deg``: σ of the kernel on η and heading, eq. 40.
    - ``resample_below``: resample when ESS < resample_below · N; 1 or more: every step (the
      paper's Algorithm 1).
    - ``thrust_error``: σ_T, the relative error of the thrust model in [0, 0.5]; it widens
      eq. 27's bounds on η (``core.mass.filter``).
    - ``particles``: N; the default is the paper's million, at which the take-off segment's ±2σ
      covers the recorded mass in 59 of 60 runs (docs/models/mass.md, "Real flights").
    - ``segment_choice``: auto, takeoff, longest or whole (``core.mass.whole_climb``).
    - ``answer``: which estimate answers (``core.mass.answer``): ``auto`` (the particle filter
      on the take-off segment, the segment posterior on any other single segment), ``filter``
      or ``posterior``; ``viz-app estimate`` and the Mass tab apply it, :func:`estimate_mass`
      is the particle filter's (``answered_by_posterior`` gives the other).
    - ``takeoff_eta_floor``: η_TO, the lowest take-off thrust setting (reduced or derated
      take-off) of the take-off segment's prior U(η_TO, 1) when σ_T > 0, in (0, 1], e.g.
      ``REDUCED_TAKEOFF_FLOOR``; None (default): eq. 27 there too (``core.mass.filter``).
    """

    noise_model: str = "auto"
    particles: int = 1_000_000  # the paper's size: ±2σ covers 98 % of recorded take-offs
    # (docs/models/mass.md)
    resampling: str = "residual"
    seed: int = 0
    kernel: str = "liu-west"
    sigma_kernel_mass_kg: float | None = None
    sigma_kernel_eta: float = PAPER_KERNEL_ETA
    sigma_kernel_psi_deg: float = PAPER_KERNEL_HEADING_DEG
    liu_west_delta: float = 0.8
    resample_below: float = 1.0
    fit_ar: bool = False  # fit the AR(1) models (eq. 30) on the segment instead of Table IV
    display_max: int = 20_000  # particles a snapshot keeps for display
    thrust_error: float = THRUST_ERROR
    segment_choice: str = DEFAULT_SEGMENT_CHOICE
    takeoff_eta_floor: float | None = None
    answer: str = "auto"

    def __post_init__(self) -> None:
        _choice("answer", self.answer, ANSWERS)
        _choice("noise model", self.noise_model, NOISE_CHOICES)
        _choice("resampling", self.resampling, tuple(RESAMPLERS))
        _choice("kernel", self.kernel, KERNELS)
        _choice("segment choice", self.segment_choice, SEGMENT_CHOICES)
        _whole("particles", self.particles, MIN_PARTICLES)
        _whole("seed", self.seed, 0)
        _whole("display_max", self.display_max, 1)
        if self.sigma_kernel_mass_kg is not None:
            _number("sigma_kernel_mass_kg", self.sigma_kernel_mass_kg, positive=True)
        _number("sigma_kernel_eta", self.sigma_kernel_eta, positive=False)
        _number("sigma_kernel_psi_deg", self.sigma_kernel_psi_deg, positive=False)
        _number("resample_below", self.resample_below, positive=False)
        _number("thrust_error", self.thrust_error, positive=False)
        check_fields(self, {"particles": "particles", "seed": "seed",
                            "sigma_kernel_mass_kg": "kernel_sigma",
                            "thrust_error": "thrust_error"})
        floor = self.takeoff_eta_floor
        if floor is not None and not (isinstance(floor, numbers.Real)
                                      and not isinstance(floor, bool) and 0.0 < floor <= 1.0):
            raise ParameterError(f"takeoff_eta_floor must be in (0, 1] or None, got {floor!r}")
        delta = self.liu_west_delta
        if not (isinstance(delta, numbers.Real) and 1.0 / 3.0 < float(delta) <= 1.0):
            raise ParameterError(f"liu_west_delta must be in (1/3, 1] (a = (3δ − 1)/(2δ) in "
                                 f"(0, 1]), got {delta!r}")
        if not isinstance(self.fit_ar, bool):
            raise ParameterError(f"fit_ar must be True or False, got {self.fit_ar!r}")


def _choice(name: str, value: object, known: tuple[str, ...]) -> None:
    if value not in known:
        raise ParameterError(f"unknown {name} {value!r}; known: " + ", ".join(known))


def _whole(name: str, value: object, least: int) -> None:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(f"{name} must be a whole number, got {value!r}")
    if value < least:
        raise ParameterError(f"{name} must be at least {least}, got {value}")


def _number(name: str, value: object, *, positive: bool) -> None:
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    x = float(value) if ok else math.nan  # type: ignore[arg-type]
    if not math.isfinite(x) or (positive and x <= 0) or x < 0:
        kind = "a positive number" if positive else "a number ≥ 0"
        raise ParameterError(f"{name} must be {kind}, got {value!r}")
