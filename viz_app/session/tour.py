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
                 order: float | None = None) -> None:
        """``order``: where the folder goes in the panel (viser's order; None: at the end)."""
        self.session, self.step = session, 0
        with gui.add_folder("Guided tour", expand_by_default=True, order=order):
            self.text = gui.add_markdown("")
            self.back = gui.add_button("◀ Back", hint="The previous step")
            self.next = gui.add_button("Next ▶", hint="The next step: moves the controls")
        self.back.on_click(guard.callback(lambda: self.go(self.step - 1)))
        self.next.on_click(guard.callback(lambda: self.go(self.step + 1)))
        self._show()

    def go(self, step: int) -> None:
        """Show step ``step`` (clipped) and do what it does."""
        self.step = int(np.clip(step, 0, len(STEPS) - 1))
        STEPS[self.step].act(self.session)
        self._show()

    def _show(self) -> None:
        st = STEPS[self.step]
        self.text.content = f"**{self.step + 1}/{len(STEPS)} · {st.title}.** {st.text}"
        self.back.disabled = self.step == 0
        self.next.disabled = self.step == len(STEPS) - 1
