"""The Mass tab's handles, read into a ``MassSettings``; the take-off prior's labels."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import viser

from core.mass import (
    KERNELS,
    NOISE_CHOICES,
    REDUCED_TAKEOFF_FLOOR,
    RESAMPLERS,
    MassSettings,
)
from viz_app.shared.guard import check_choice, check_range

PARTICLES = ("1000", "10000", "100000")
SEED_MAX = 2**31 - 1
THRUST_ERROR_MAX = 0.3  # the slider's top (core allows 0.5)
# Take-off segment's prior of η: label → MassSettings.takeoff_eta_floor
TAKEOFF_PRIORS = {"eq. 27": None,
                  f"reduced (≥ {REDUCED_TAKEOFF_FLOOR:.0%})": REDUCED_TAKEOFF_FLOOR}
KERNEL_NOTE = ("*Kernel σ is off: it sets the random walk of eq. 40 (the paper kernel); "
               "Liu–West draws its spread from the cloud itself.*")


def takeoff_label(floor: float | None) -> str:
    """The Take-off thrust dropdown's label of ``MassSettings.takeoff_eta_floor``."""
    for label, value in TAKEOFF_PRIORS.items():
        if value == floor:
            return label
    raise ValueError(f"take-off thrust floor {floor!r} is not one the app offers")


@dataclass
class MassControls:
    status: viser.GuiMarkdownHandle
    noise: viser.GuiDropdownHandle[str]
    particles: viser.GuiDropdownHandle[str]
    kernel: viser.GuiDropdownHandle[str]
    kernel_sigma: viser.GuiSliderHandle[float]
    kernel_note: viser.GuiMarkdownHandle
    resampling: viser.GuiDropdownHandle[str]
    resample_below: viser.GuiSliderHandle[float]
    thrust_error: viser.GuiSliderHandle[float]
    takeoff_prior: viser.GuiDropdownHandle[str]
    seed: viser.GuiNumberHandle[int]
    reset: viser.GuiButtonHandle
    follow: viser.GuiCheckboxHandle
    goto_climb: viser.GuiButtonHandle
    progress: Any  # viser's GuiProgressBarHandle, which viser does not export

    @classmethod
    def build(cls, gui: viser.GuiApi, s: MassSettings) -> MassControls:
        options = tuple(sorted({*PARTICLES, str(s.particles)}, key=int))
        return cls(
            status=gui.add_markdown(""),
            noise=gui.add_dropdown("Noise model", NOISE_CHOICES, initial_value=s.noise_model,
                                   hint="Σn of Sun et al. eq. 28, or from NACp/NACv"),
            particles=gui.add_dropdown("Particles", options, initial_value=str(s.particles)),
            kernel=gui.add_dropdown(
                "Kernel", KERNELS, initial_value=s.kernel,
                hint="liu-west: shrinkage kernel keeping the cloud's spread (default); paper: "
                     "the random walk of eq. 40"),
            kernel_sigma=gui.add_slider(
                "Kernel σ (kg)", 0.0, 1000.0, 10.0, s.sigma_kernel_mass_kg or 0.0,
                hint="σ of the mass kernel, eq. 40 (paper kernel); 0: the paper's 0.4 % of "
                     "MTOW − OEW"),
            kernel_note=gui.add_markdown(KERNEL_NOTE, visible=s.kernel != "paper"),
            resampling=gui.add_dropdown("Resampling", tuple(RESAMPLERS),
                                        initial_value=s.resampling),
            resample_below=gui.add_slider(
                "Resample if ESS < r·N, r", 0.0, 1.0, 0.05, min(s.resample_below, 1.0),
                hint="1: resample every step (the paper); below 1: only when the effective "
                     "sample size falls under r·N, else the weights carry over"),
            thrust_error=gui.add_slider(
                "Thrust-model error σ_T", 0.0, THRUST_ERROR_MAX, 0.01,
                min(s.thrust_error, THRUST_ERROR_MAX),
                hint="Relative error of openap's thrust: η may lie 2.5 σ_T outside eq. 27's "
                     "band and ±2σ includes it; 0: the paper's filter"),
            takeoff_prior=gui.add_dropdown(
                "Take-off thrust", tuple(TAKEOFF_PRIORS),
                initial_value=takeoff_label(s.takeoff_eta_floor),
                hint="The take-off segment's prior of η: eq. 27 (a heavy aircraft at nearly "
                     "full thrust), or any thrust from 75 % (reduced or derated take-off, "
                     "AC 25-13); acts when σ_T > 0"),
            seed=gui.add_number("Seed", s.seed, min=0, max=SEED_MAX, step=1),
            reset=gui.add_button("Reset", hint="Back to the default mass settings"),
            follow=gui.add_checkbox("Follow time", True,
                                    hint="Show the step of the current time; off: the latest "
                                         "step computed"),
            goto_climb=gui.add_button("Go to the target's climb"),
            progress=gui.add_progress_bar(0.0, animated=False))

    @property
    def inputs(self) -> tuple[Any, ...]:
        """The handles a settings object is read from."""
        return (self.noise, self.particles, self.kernel, self.kernel_sigma, self.resampling,
                self.resample_below, self.thrust_error, self.takeoff_prior, self.seed)

    def read(self, current: MassSettings) -> MassSettings:
        """The handles' values over ``current``; ValueError when one is not among the widget's
        choices or outside its range."""
        sigma = check_range(self.kernel_sigma.label, self.kernel_sigma)
        if check_choice(self.kernel.label, self.kernel) != "paper":
            sigma = current.sigma_kernel_mass_kg or 0.0  # acts on eq. 40 only: no rerun
        seed = check_range(self.seed.label, self.seed)
        return dataclasses.replace(
            current, noise_model=check_choice(self.noise.label, self.noise),
            particles=int(check_choice(self.particles.label, self.particles)),
            kernel=check_choice(self.kernel.label, self.kernel),
            sigma_kernel_mass_kg=sigma or None,
            resampling=check_choice(self.resampling.label, self.resampling),
            resample_below=check_range(self.resample_below.label, self.resample_below),
            thrust_error=check_range(self.thrust_error.label, self.thrust_error),
            takeoff_eta_floor=TAKEOFF_PRIORS[check_choice(self.takeoff_prior.label,
                                                           self.takeoff_prior)],
            seed=int(seed))

    def show(self, s: MassSettings) -> None:
        """Put the handles to ``s`` (call inside :meth:`Guard.writing`)."""
        self.noise.value, self.particles.value = s.noise_model, str(s.particles)
        self.kernel.value = s.kernel
        self.kernel_sigma.value = s.sigma_kernel_mass_kg or 0.0
        self.resampling.value, self.seed.value = s.resampling, s.seed
        self.resample_below.value = min(s.resample_below, 1.0)
        self.thrust_error.value = min(s.thrust_error, THRUST_ERROR_MAX)
        self.takeoff_prior.value = takeoff_label(s.takeoff_eta_floor)

    def disable(self, disabled: bool, kernel: str = "paper") -> None:
        """All inputs off (``disabled``: nothing to run on), else the kernel σ only off
        under a kernel it does not act on, with the note saying why."""
        for h in (*self.inputs, self.reset, self.follow, self.goto_climb):
            h.disabled = disabled
        self.kernel_sigma.disabled = disabled or kernel != "paper"
        self.kernel_note.visible = kernel != "paper"
