"""The guided tour: the learner walk-through of docs/guide/app.md as steps a user clicks through.

Each step says what to look at and moves the controls itself (speed and Play, the time, the
Learn stage, α), through the controls' own callbacks, so what the tour does is what a user's
click would do. The tour does not move the camera (viser sets a tab's camera only once the
browser has reported one).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import viser

from viz_app.shared.guard import Guard


class Guided(Protocol):
    """What the tour drives; the session (``viz_app/session/session.py``) implements it, each
    through the controls' own callbacks."""

    def aim(self, close: bool) -> None:
        """The camera on the whole area, or ``close`` on the profile column."""

    def open_tab(self, label: str) -> None: ...

    def play(self, speed: str) -> None:
        """Set the playback speed (a label of the Speed dropdown) and play."""

    def pause(self) -> None: ...

    def seek(self, t_s: float) -> None:
        """Go to ``t_s`` seconds since the file's start."""

    def show_stage(self, stage: str) -> None:
        """Show the Learn tab's stage ``stage``."""

    def set_alpha(self, alpha: float) -> None: ...

    def largest_update_second(self) -> float | None:
        """The second whose update moved the wind estimate most (seconds since the file's
        start), or None without an estimate or a report."""

    def climb_start(self) -> float | None:
        """The start of the mass filter's climb segment (seconds since the file's start), or
        None without one."""

    def set_noise_model(self, model: str) -> None:
        """Pick the Mass tab's noise model (an option of its dropdown)."""


@dataclass(frozen=True)
class TourStep:
    title: str
    text: str
    act: Callable[[Guided], None]


def _overview(s: Guided) -> None:
    s.aim(close=False)


def _play_60(s: Guided) -> None:
    s.aim(close=True)
    s.open_tab("Wind")
    s.play("60×")


def _building_c(s: Guided) -> None:
    s.pause()
    t = s.largest_update_second()
    if t is not None:
        s.seek(t)
    s.show_stage("wind: building C")
    s.open_tab("Learn")


def _alpha(s: Guided) -> None:
    s.show_stage("wind: S and K")
    s.set_alpha(3.0)
    s.open_tab("Wind")


def _climb(s: Guided) -> None:
    s.aim(close=False)
    s.open_tab("Mass")


def _cloud_narrows(s: Guided) -> None:
    t = s.climb_start()
    if t is not None:
        s.seek(t)
    s.open_tab("Mass")
    s.play("1×")


def _weight(s: Guided) -> None:
    s.pause()
    s.show_stage("mass: weight")
    s.open_tab("Learn")


def _narrow_noise(s: Guided) -> None:
    s.set_noise_model("n1")
    s.open_tab("Mass")


CLIMB_STEPS: tuple[TourStep, ...] = (
    TourStep("One climb",
             "One aircraft's climb, coloured by altitude. The Mass tab, now open, runs the "
             "particle filter of Sun et al. on a straight piece of it: each point of the cloud "
             "is a guess of the mass m and the thrust setting η. Press **Next**.", _climb),
    TourStep("The cloud narrows",
             "Playing from the segment's start at 1×: at every second the observed climb "
             "weighs the guesses, and the cloud draws in along the m–η ridge (a heavier "
             "aircraft with more thrust climbs alike). The ±2σ band of m over time narrows "
             "with it.", _cloud_narrows),
    TourStep("One step, step by step",
             "Paused. The Learn tab, now open, shows *weight*: how far each particle's "
             "predicted position and speeds lie from the observation, in units of the noise "
             "model's σ (eq. 39), sets its weight.", _weight),
    TourStep("A narrower noise model",
             "The noise model is now n1, which assumes more precise ADS-B than most "
             "transponders give. Where that is too little noise, fewer particles keep weight "
             "and the Mass tab's evidence and coverage (below the plots) fall; where the data "
             "are that precise (a recording of the aircraft's own systems), n1 wins. Compare "
             "it with n2 or n3.", _narrow_noise),
)

STEPS: tuple[TourStep, ...] = (
    TourStep("The terminal area",
             "Tracks coloured by altitude, aircraft in the air now, and over the station a "
             "column of arrows: the estimated wind profile (open *Scene legend* for the "
             "colours). Press **Next** to start the clock.", _overview),
    TourStep("Reports arrive",
             "Playing at 60×, the camera on the profile column: report arrows appear where "
             "aircraft fly, and the column settles; its arrows' colour (the legend's 2σ "
             "scale) moves down the scale where reports are dense and stays at its red end "
             "above the traffic.", _play_60),
    TourStep("One update, step by step",
             "Paused at the second whose update moved the estimate most. The Learn tab, now "
             "open, shows *building C*: each report's two weights on the bins around it "
             "(eq. 6–7).",
             _building_c),
    TourStep("Distance counts",
             "α is now 3 per NM: R = R_alt + α·d (eq. 10) grows with the report's distance, so "
             "far reports get a small gain (*S and K* in the Learn tab). Watch √P over time "
             "in the Wind tab, open again.", _alpha),
)


class Tour:
    """The tour's folder: the step's text, Back and Next."""

    def __init__(self, gui: viser.GuiApi, guard: Guard, session: Guided,
                 order: float | None = None, steps: tuple[TourStep, ...] = STEPS) -> None:
        """``order``: where the folder goes in the panel (viser's order; None: at the end);
        ``steps``: the tour (:data:`STEPS` for a terminal area, :data:`CLIMB_STEPS` for a
        single climb)."""
        self.session, self.step, self.steps = session, 0, steps
        with gui.add_folder("Guided tour: start here", expand_by_default=False, order=order):
            self.text = gui.add_markdown("")
            self.back = gui.add_button("◀ Back", hint="The previous step")
            self.next = gui.add_button("Next ▶", hint="The next step: moves the controls")
        self.back.on_click(guard.callback(lambda: self.go(self.step - 1)))
        self.next.on_click(guard.callback(lambda: self.go(self.step + 1)))
        self._show()

    def go(self, step: int) -> None:
        """Show step ``step`` (clipped) and do what it does."""
        self.step = int(np.clip(step, 0, len(self.steps) - 1))
        self.steps[self.step].act(self.session)
        self._show()

    def _show(self) -> None:
        st, n = self.steps[self.step], len(self.steps)
        self.text.content = f"**{self.step + 1}/{n} · {st.title}.** {st.text}"
        self.back.disabled = self.step == 0
        self.next.disabled = self.step == n - 1
