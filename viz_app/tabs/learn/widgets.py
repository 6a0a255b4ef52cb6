"""The Learn tab's own widgets below the stage text: the one- and two-bin lessons' sliders, the
stage's plot, and "Jump to a second where the update is visible".

:class:`LessonWidgets` builds them at a given place (``order``) in the tab and shows only what
the chosen stage uses; :meth:`LessonWidgets.numbers` reads the sliders into
:class:`viz_app.tabs.learn.lessons.first_steps.LessonNumbers`, refusing a value that is not a finite
number inside the slider's range (a forged client message).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import plotly.graph_objects as go
import viser

from viz_app.tabs.learn.lessons.first_steps import LessonNumbers


@dataclass(frozen=True)
class SliderSpec:
    field: str
    label: str
    lo: float
    hi: float
    step: float
    hint: str


SLIDERS = (
    SliderSpec("p0", "P₀ (m/s)²", 0.5, 400.0, 0.5, "The initial variance of the estimate"),
    SliderSpec("q", "Q (m/s)² per s", 0.0, 10.0, 0.1, "Variance added at every predict"),
    SliderSpec("r", "R (m/s)²", 0.5, 50.0, 0.5, "Variance of each report"),
    SliderSpec("report", "Report y (m/s)", 0.0, 30.0, 0.5, "The wind speed each report says"),
    SliderSpec("report_alt_ft", "Report altitude (ft)", 0.0, 500.0, 10.0,
               "Two bins: where the first report lies between 0 and 500 ft"),
)
JUMP = "Jump to a second where the update is visible"


class LessonWidgets:
    """Sliders, plot and jump button of the Learn tab (see the module docstring)."""

    def __init__(self, gui: viser.GuiApi, order: float) -> None:
        start = LessonNumbers()
        self.folder = gui.add_folder("Your numbers", order=order, expand_by_default=True)
        with self.folder:
            self.sliders = {
                s.field: gui.add_slider(s.label, s.lo, s.hi, s.step,
                                        float(getattr(start, s.field)), hint=s.hint)
                for s in SLIDERS}
        self.jump = gui.add_button(JUMP, order=order + 0.01, visible=False,
                                   hint="Moves the time to the second with the largest |K e|")
        self.plot = gui.add_plotly(go.Figure(), aspect=0.85, order=order + 0.02, visible=False,
                                   config={"displayModeBar": False})
        self.shown_key: object = None  # what the plot shows now (redrawn only on a change)
        self.show_parts(sliders=False, altitude=False, jump=False, plot=False)

    def numbers(self) -> LessonNumbers:
        values = {}
        for s in SLIDERS:
            v = self.sliders[s.field].value
            if not isinstance(v, (int, float)) or not math.isfinite(v) or not s.lo <= v <= s.hi:
                raise ValueError(f"{s.label} must be a number in [{s.lo:g}, {s.hi:g}], got {v!r}")
            values[s.field] = float(v)
        return LessonNumbers(**values)

    def show_parts(self, *, sliders: bool, altitude: bool, jump: bool, plot: bool) -> None:
        self.folder.visible = sliders
        for s in SLIDERS:
            self.sliders[s.field].visible = sliders and (altitude or s.field != "report_alt_ft")
        self.jump.visible = jump
        self.plot.visible = plot
        if not plot:
            self.shown_key = None

    def draw(self, key: object, figure: go.Figure, aspect: float) -> None:
        """Show ``figure`` (height/width ``aspect``) unless the plot already shows what ``key``
        names."""
        if key != self.shown_key:
            self.plot.aspect = aspect
            self.plot.figure = figure
            self.shown_key = key


__all__ = ["JUMP", "SLIDERS", "LessonWidgets", "SliderSpec"]
