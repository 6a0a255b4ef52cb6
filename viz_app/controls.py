"""The GUI handles of each tab, typed, and the one way settings travel between them and the app.

Settings flow one way. A user's change of a handle runs its callback, which reads *all* of the
tab's handles into a new frozen settings object (``dataclasses.replace`` of the current one; a
value outside a widget's range or choices raises ValueError, since a browser can send anything)
and hands it to the tab's owner, which reruns once when it differs from what it has.

The program writes handles only inside :meth:`Guard.writing`. viser runs ``on_update``
callbacks synchronously when Python assigns ``handle.value``; under the guard those callbacks
return at once, so a Reset that writes six handles applies the defaults once, not six times.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import viser

from core import LIMITS
from core.mass import (
    KERNELS,
    NOISE_CHOICES,
    REDUCED_TAKEOFF_FLOOR,
    RESAMPLERS,
    MassSettings,
)
from core.wind import WindSettings

log = logging.getLogger("viz_app")

SPEEDS = {"1×": 1.0, "10×": 10.0, "30×": 30.0, "60×": 60.0, "300×": 300.0}
PARTICLES = ("1000", "10000", "100000")
BIN_WIDTHS = ("250", "500", "1000")
SEED_MAX = 2**31 - 1
THRUST_ERROR_MAX = 0.3  # the slider's top (core allows 0.5)
# Take-off segment's prior of η: label → MassSettings.takeoff_eta_floor
TAKEOFF_PRIORS = {"eq. 27": None,
                  f"reduced (≥ {REDUCED_TAKEOFF_FLOOR:.0%})": REDUCED_TAKEOFF_FLOOR}
R_ALT_STEP = 0.25  # (m/s)²
KERNEL_NOTE = ("*Kernel σ is off: it sets the random walk of eq. 40 (the paper kernel); "
               "Liu–West draws its spread from the cloud itself.*")


class Refused(ValueError):
    """A value the controls refused (out of range, not an option); the tab is told, with the
    range, and the server logs one line, no traceback."""


class Guard:
    """The tab's lock, its "the program is writing handles" flag, and every callback's wrapper.

    viser runs callbacks on a thread pool: each runs under ``lock`` (an RLock: the callbacks that
    an assignment runs synchronously, in the same thread, enter it again and find ``writing``).
    An error in a callback is shown to the tab, never raised into viser's pool.
    """

    def __init__(self, notify: Callable[[str, str], None]) -> None:
        self.lock = threading.RLock()
        self._notify = notify
        self._depth = 0

    def notify(self, title: str, body: str) -> None:
        """A notice in the tab (from any thread)."""
        self._notify(title, body)

    @contextmanager
    def writing(self) -> Iterator[None]:
        """Handles written in this block do not run their callbacks' actions."""
        with self.lock:
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1

    def read_or_revert(self, controls: Any, current: Any, what: str) -> Any:
        """``controls.read(current)``: new settings from the handles; a refused value puts
        ``current`` back in the handles and raises :class:`Refused` naming ``what``."""
        try:
            return controls.read(current)
        except ValueError as exc:
            with self.writing():
                controls.show(current)
            raise Refused(f"{what}: {exc}") from None

    def callback(self, action: Callable[[], None], *, locked: bool = True
                 ) -> Callable[[Any], None]:
        """A viser callback running ``action`` once per user action (``locked``: under the lock;
        False for an action that waits on the browser and must not block the tab meanwhile)."""

        def run(_event: Any) -> None:
            try:
                if not locked:
                    action()
                    return
                with self.lock:
                    if self._depth:
                        return  # the program's own write, not the user's
                    action()
            except Refused as exc:  # a value out of its range: the user's, not a fault
                log.info("refused: %s", exc)
                self._notify("Not applied", str(exc))
            except Exception as exc:
                log.warning("callback failed: %s\n%s", exc, traceback.format_exc())
                self._notify("Not applied", str(exc))

        return run


def _check_range(name: str, handle: Any, limit: str | None = None) -> float:
    """The handle's value when inside the widget's range and ``LIMITS[limit]`` (the table the
    command line uses too); ValueError otherwise."""
    v = float(handle.value)
    if not handle.min <= v <= handle.max:  # also refuses NaN
        raise ValueError(f"{name} = {handle.value} is outside {handle.min}..{handle.max}")
    if limit is not None:
        LIMITS[limit].check(v, name)
    return v


def _check_choice(name: str, handle: Any) -> str:
    v = str(handle.value)
    if v not in handle.options:
        raise ValueError(f"{name} = {handle.value!r} is not one of {', '.join(handle.options)}")
    return v


# --- playback ---------------------------------------------------------------------------------


@dataclass
class PlaybackControls:
    clock: viser.GuiMarkdownHandle
    time_slider: viser.GuiSliderHandle[int]
    play: viser.GuiButtonHandle
    back: viser.GuiButtonHandle
    forward: viser.GuiButtonHandle
    speed: viser.GuiDropdownHandle[str]

    @classmethod
    def build(cls, gui: viser.GuiApi, duration_s: int, speed: str = "10×") -> PlaybackControls:
        with gui.add_folder("Playback"):
            clock = gui.add_markdown("")
            time_slider = gui.add_slider("Time (s)", 0, max(duration_s, 1), 1, 0)
            play = gui.add_button("Play", hint="Play / pause the time")
            with gui.add_folder("Step", expand_by_default=True):
                back = gui.add_button("◀ Step back", hint="One second back")
                forward = gui.add_button("Step forward ▶", hint="One second on")
            speed_dd = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value=speed)
        return cls(clock, time_slider, play, back, forward, speed_dd)


# --- wind -------------------------------------------------------------------------------------


@dataclass
class WindControls:
    alpha: viser.GuiSliderHandle[float]
    q: viser.GuiSliderHandle[float]
    r_alt: viser.GuiSliderHandle[float]
    bin_ft: viser.GuiDropdownHandle[str]
    reset: viser.GuiButtonHandle
    status: viser.GuiMarkdownHandle

    @classmethod
    def build(cls, gui: viser.GuiApi, s: WindSettings) -> WindControls:
        return cls(
            alpha=gui.add_slider("α (per NM)", 0.0, 5.0, 0.05, s.alpha,
                                 hint="(m/s)² added to R per NM from the own track, eq. 10"),
            q=gui.add_slider("Q", 0.0, 0.1, 0.001, s.q,
                             hint="(m/s)² added to P every second, eq. 12"),
            # R_alt = 0 can make S singular (core.limits): the slider starts one step above
            r_alt=gui.add_slider("R_alt", R_ALT_STEP, 25.0, R_ALT_STEP, s.r_alt,
                                 hint="(m/s)² of a report on the own track, eq. 10"),
            bin_ft=gui.add_dropdown("Bin width (ft)", BIN_WIDTHS,
                                    initial_value=f"{s.bin_ft:.0f}"),
            reset=gui.add_button("Reset", hint="Back to the default wind settings"),
            status=gui.add_markdown(""))

    @property
    def inputs(self) -> tuple[Any, ...]:
        """The handles a settings object is read from."""
        return (self.alpha, self.q, self.r_alt, self.bin_ft)

    def read(self, current: WindSettings) -> WindSettings:
        """The handles' values over ``current``; ValueError when one is outside its control
        (a forged bin width of 1 ft would make the filter's matrices huge)."""
        new = dataclasses.replace(
            current, alpha=_check_range("α", self.alpha, "alpha"),
            q=_check_range("Q", self.q, "q"), r_alt=_check_range("R_alt", self.r_alt, "r_alt"),
            bin_ft=float(_check_choice("bin width", self.bin_ft)))
        _ = new.speed_params, new.direction_params  # validates α, Q, R_alt together
        return new

    def show(self, s: WindSettings) -> None:
        """Put the handles to ``s`` (call inside :meth:`Guard.writing`)."""
        self.alpha.value, self.q.value, self.r_alt.value = s.alpha, s.q, s.r_alt
        self.bin_ft.value = f"{s.bin_ft:.0f}"


# --- mass -------------------------------------------------------------------------------------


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
        sigma = _check_range(self.kernel_sigma.label, self.kernel_sigma, "kernel_sigma")
        if _check_choice(self.kernel.label, self.kernel) != "paper":
            sigma = current.sigma_kernel_mass_kg or 0.0  # acts on eq. 40 only: no rerun
        seed = _check_range(self.seed.label, self.seed, "seed")
        return dataclasses.replace(
            current, noise_model=_check_choice(self.noise.label, self.noise),
            particles=int(_check_choice(self.particles.label, self.particles)),
            kernel=_check_choice(self.kernel.label, self.kernel),
            sigma_kernel_mass_kg=sigma or None,
            resampling=_check_choice(self.resampling.label, self.resampling),
            resample_below=_check_range(self.resample_below.label, self.resample_below),
            thrust_error=_check_range(self.thrust_error.label, self.thrust_error),
            takeoff_eta_floor=TAKEOFF_PRIORS[_check_choice(self.takeoff_prior.label,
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


# --- learn and export -------------------------------------------------------------------------


@dataclass
class LearnControls:
    stage: viser.GuiDropdownHandle[str]
    text: viser.GuiMarkdownHandle
    question: viser.GuiDropdownHandle[str]
    question_text: viser.GuiMarkdownHandle
    answer: viser.GuiDropdownHandle[str]
    reveal: viser.GuiButtonHandle
    feedback: viser.GuiMarkdownHandle

    @classmethod
    def build(cls, gui: viser.GuiApi, stages: list[str], questions: list[str]
              ) -> LearnControls:
        stage = gui.add_dropdown("Stage", tuple(stages), initial_value=stages[0])
        text = gui.add_markdown("")
        with gui.add_folder("Predict, then reveal", expand_by_default=True):
            labels = tuple(f"{i + 1}. {q[:48]}" for i, q in enumerate(questions))
            question = gui.add_dropdown("Question", labels, initial_value=labels[0])
            question_text = gui.add_markdown("")
            answer = gui.add_dropdown("Your answer", ("?",), initial_value="?")
            reveal = gui.add_button("Reveal", hint="Check your prediction")
            feedback = gui.add_markdown("")
        return cls(stage, text, question, question_text, answer, reveal, feedback)


@dataclass
class ExportControls:
    csv: viser.GuiButtonHandle
    json: viser.GuiButtonHandle
    screenshot: viser.GuiButtonHandle
    recording: viser.GuiButtonHandle

    @classmethod
    def build(cls, gui: viser.GuiApi) -> ExportControls:
        return cls(gui.add_button("Estimates (CSV)"), gui.add_button("Estimates (JSON)"),
                   gui.add_button("Screenshot (PNG)"), gui.add_button("Scene recording (.viser)"))
