"""The Wind tab's handles: α, Q, R_alt, the bin width, Reset, read into a ``WindSettings``.

R_alt and Q span decades (R_alt 0.01 … 10⁴ (m/s)², the command line's range; Q 10⁻⁷ … 0.1,
where a Q fitted to Mode-S winds lies near 10⁻⁵): each has a box with the exact value and a
slider under it that moves it on a log scale (log₁₀, a mark at each decade). α's slider steps
in 10⁻⁵, so a fitted α such as 0.00084 shows as it is.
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
Q_LOG_MIN, Q_MAX = 1e-7, 0.1  # (m/s)²/s: the log slider's lower end (the box takes 0), the top
LOG_STEP = 0.01  # of the log₁₀ sliders
ALPHA_STEP = 1e-5  # (m/s)²/NM


@dataclass(frozen=True)
class LogScale:
    """A log₁₀ slider over [lo, hi] for a box that holds the exact value."""

    lo: float
    hi: float

    @property
    def range(self) -> tuple[float, float]:
        return math.log10(self.lo), math.log10(self.hi)

    @property
    def marks(self) -> tuple[tuple[float, str], ...]:
        """A mark at each decade."""
        a, b = self.range
        return tuple((float(e), f"{10.0 ** e:g}") for e in range(round(a), round(b) + 1))

    def position(self, value: float) -> float:
        """The slider's position for a value (clipped to its range)."""
        a, b = self.range
        return round(min(max(math.log10(max(value, self.lo)), a), b), 2)

    @staticmethod
    def value_at(position: float) -> float:
        """The value a position stands for, to three significant digits."""
        return float(f"{10.0 ** position:.3g}")


R_ALT_SCALE = LogScale(R_ALT_MIN, R_ALT_MAX)
Q_SCALE = LogScale(Q_LOG_MIN, Q_MAX)


@dataclass
class WindControls:
    alpha: viser.GuiSliderHandle[float]
    q: viser.GuiNumberHandle[float]
    q_log: viser.GuiSliderHandle[float]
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
            q=gui.add_number("Q", s.q, min=0.0, max=Q_MAX, step=Q_LOG_MIN,
                             hint="(m/s)² added to P every second, eq. 12"),
            q_log=gui.add_slider("log₁₀ Q", *Q_SCALE.range, LOG_STEP, Q_SCALE.position(s.q),
                                 marks=Q_SCALE.marks, hint="Q on a log scale: one mark per decade"),
            r_alt=gui.add_number("R_alt", s.r_alt, min=R_ALT_MIN, max=R_ALT_MAX, step=R_ALT_MIN,
                                 hint="(m/s)² of a report on the own track, eq. 10"),
            r_alt_log=gui.add_slider("log₁₀ R_alt", *R_ALT_SCALE.range, LOG_STEP,
                                     R_ALT_SCALE.position(s.r_alt), marks=R_ALT_SCALE.marks,
                                     hint="R_alt on a log scale: one mark per decade"),
            bin_ft=gui.add_dropdown("Bin width (ft)", BIN_WIDTHS,
                                    initial_value=f"{s.bin_ft:.0f}"),
            reset=gui.add_button("Reset", hint="Back to the default wind settings"),
            status=gui.add_markdown(""))

    @property
    def inputs(self) -> tuple[Any, ...]:
        """The handles a settings object is read from."""
        return (self.alpha, self.q, self.r_alt, self.bin_ft)

    def logs(self) -> dict[str, tuple[Any, Any, LogScale, str]]:
        """Each log slider by name: (slider, its box, its scale, its setting)."""
        return {"log₁₀ R_alt": (self.r_alt_log, self.r_alt, R_ALT_SCALE, "r_alt"),
                "log₁₀ Q": (self.q_log, self.q, Q_SCALE, "q")}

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
        for slider, _, scale, name in self.logs().values():
            slider.value = scale.position(getattr(s, name))
        self.bin_ft.value = f"{s.bin_ft:.0f}"

    def follow_box(self, s: WindSettings) -> None:
        """The log sliders to the values ``s`` has (typed in their boxes); nothing where a
        slider already stands for its value (the change came from it: a later drag is not
        undone). Call inside :meth:`Guard.writing`."""
        for slider, _, scale, name in self.logs().values():
            value = float(getattr(s, name))
            if scale.value_at(float(slider.value)) != value:
                slider.value = scale.position(value)

    def follow_log(self, name: str) -> None:
        """The box to its log slider's value (call inside :meth:`Guard.writing`)."""
        slider, box, scale, _ = self.logs()[name]
        box.value = scale.value_at(float(slider.value))
