"""The Wind tab's handles: α, Q, R_alt, the bin width, Reset, read into a ``WindSettings``.

R_alt spans decades (0.01 … 10⁴ (m/s)², the command line's range): its box holds the exact
value, the slider beside it moves it on a log scale (log₁₀ R_alt, a mark at each decade).
α's slider steps in 10⁻⁵, so a fitted α such as 0.00084 shows as it is.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import viser

from core import LIMITS
from core.wind import WindSettings
from viz_app.shared.guard import check_choice, check_range

BIN_WIDTHS = ("250", "500", "1000")
# R_alt = 0 can make S singular (core.limits): the box starts at 0.01; it ends where the
# command line's range does
R_ALT_MIN, R_ALT_MAX = 0.01, LIMITS["r_alt"].hi  # (m/s)²
LOG_STEP = 0.01  # of the log₁₀ R_alt slider
ALPHA_STEP = 1e-5  # (m/s)²/NM
DECADES = tuple((float(e), f"{10.0 ** e:g}")
                for e in range(round(math.log10(R_ALT_MIN)), round(math.log10(R_ALT_MAX)) + 1))


def log_position(r_alt: float) -> float:
    """The log slider's position for an R_alt (clipped to its range)."""
    lo, hi = math.log10(R_ALT_MIN), math.log10(R_ALT_MAX)
    return round(min(max(math.log10(max(r_alt, R_ALT_MIN)), lo), hi), 2)


def r_alt_at(position: float) -> float:
    """The R_alt a log slider position stands for, to three significant digits."""
    return float(f"{10.0 ** position:.3g}")


@dataclass
class WindControls:
    alpha: viser.GuiSliderHandle[float]
    q: viser.GuiSliderHandle[float]
    r_alt: viser.GuiNumberHandle[float]
    r_alt_log: viser.GuiSliderHandle[float]
    bin_ft: viser.GuiDropdownHandle[str]
    reset: viser.GuiButtonHandle
    status: viser.GuiMarkdownHandle

    @classmethod
    def build(cls, gui: viser.GuiApi, s: WindSettings) -> WindControls:
        return cls(
            alpha=gui.add_slider("α (per NM)", 0.0, 5.0, ALPHA_STEP, s.alpha,
                                 hint="(m/s)² added to R per NM from the own track, eq. 10"),
            q=gui.add_slider("Q", 0.0, 0.1, 0.001, s.q,
                             hint="(m/s)² added to P every second, eq. 12"),
            r_alt=gui.add_number("R_alt", s.r_alt, min=R_ALT_MIN, max=R_ALT_MAX, step=R_ALT_MIN,
                                 hint="(m/s)² of a report on the own track, eq. 10"),
            r_alt_log=gui.add_slider("log₁₀ R_alt", math.log10(R_ALT_MIN),
                                     math.log10(R_ALT_MAX), LOG_STEP, log_position(s.r_alt),
                                     marks=DECADES,
                                     hint="R_alt on a log scale: one mark per decade"),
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
        self.r_alt_log.value = log_position(s.r_alt)
        self.bin_ft.value = f"{s.bin_ft:.0f}"

    def follow_box(self, r_alt: float) -> None:
        """The log slider to an R_alt typed in the box; nothing when the slider already
        stands for it (the change came from the slider: a later drag is not undone). Call
        inside :meth:`Guard.writing`."""
        if r_alt_at(float(self.r_alt_log.value)) != r_alt:
            self.r_alt_log.value = log_position(r_alt)

    def follow_log(self) -> None:
        """The box to the log slider's R_alt (call inside :meth:`Guard.writing`)."""
        self.r_alt.value = r_alt_at(float(self.r_alt_log.value))
