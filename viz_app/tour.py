"""The guided tour: the README's learner walk-through as steps a user clicks through.

Each step says what to look at and moves the controls itself (speed and Play, the time, the
Learn stage, α), through the controls' own callbacks, so what the tour does is what a user's
click would do. The tour does not move the camera (viser sets a tab's camera only once the
browser has reported one).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import viser

from viz_app.controls import Guard
from viz_app.scene.terminal import aim_camera

if TYPE_CHECKING:
    from viz_app.session import Session


@dataclass(frozen=True)
class TourStep:
    title: str
    text: str
    act: Callable[[Session], None]


def _open_tab(s: Session, label: str) -> None:
    """Show tab ``label`` in the browser (when the session has the tab switcher)."""
    if s.tools is not None:
        s.tools.tab.select(label)


def _overview(s: Session) -> None:
    aim_camera(s.client.camera, s.app.flight)


def _play_60(s: Session) -> None:
    aim_camera(s.client.camera, s.app.flight, close=True)  # the profile column
    _open_tab(s, "Wind")
    s.playback.controls.speed.value = "60×"  # runs its callback: the playback speed
    if not s.playback.playing:
        s.playback.toggle()


def visible_update_second(s: Session) -> float | None:
    """The Learn tab's jump second (largest |K e|) in seconds since the file's start, or None
    without an estimate or a report."""
    est = s.wind.estimate
    try:
        k = s.learn.jump_second()
    except ValueError:
        return None
    return None if est is None else est.t0 + k - s.app.t_start


def _building_c(s: Session) -> None:
    if s.playback.playing:
        s.playback.toggle()
    t = visible_update_second(s)
    if t is not None:
        s.playback.seek(t)
    s.learn.controls.stage.value = "wind: building C"
    _open_tab(s, "Learn")


def _alpha(s: Session) -> None:
    s.learn.controls.stage.value = "wind: S and K"
    s.wind.controls.alpha.value = 3.0
    _open_tab(s, "Wind")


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

    def __init__(self, gui: viser.GuiApi, guard: Guard, session: Session,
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
