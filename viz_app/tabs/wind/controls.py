"""The Wind tab's handles: α, Q, R_alt, the bin width, Reset, read into a ``WindSettings``."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import viser

from core.wind import WindSettings
from viz_app.shared.guard import check_choice, check_range

BIN_WIDTHS = ("250", "500", "1000")
R_ALT_STEP = 0.25  # (m/s)²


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
        (a forged bin width of 1 ft would make the filter's matrices huge) or, checked by
        ``WindSettings`` itself, outside the core's limits."""
        new = dataclasses.replace(
            current, alpha=check_range("α", self.alpha),
            q=check_range("Q", self.q), r_alt=check_range("R_alt", self.r_alt),
            bin_ft=float(check_choice("bin width", self.bin_ft)))
        return new

    def show(self, s: WindSettings) -> None:
        """Put the handles to ``s`` (call inside :meth:`Guard.writing`)."""
        self.alpha.value, self.q.value, self.r_alt.value = s.alpha, s.q, s.r_alt
        self.bin_ft.value = f"{s.bin_ft:.0f}"
