"""The Mass tab's time plots: their axes and scales, and the effective sample size plot.

The x axis of every time plot is fixed to the climb segment's span (``segment_scale``), never
auto-ranged; the y axes leave room for "100,000". The ESS plot draws 1/Σw² against time with N,
and on its right axis Σ 1/ESS so far with the threshold above which the particles are too few
for the segment (``core.mass.collapse``, the depletion rule); the right axis grows in steps
when a run outgrows it (``depletion_top``).
"""

from __future__ import annotations

import numpy as np
import viser
import viser.uplot as uplot

from core.mass import DEPLETION, round_up_125
from viz_app.shared.uplots import add_uplot

Y_AXIS_PX = 62  # room for "100,000" left of a time plot
RIGHT_AXIS_PX = 44  # the ESS plot's Σ 1/ESS axis, and the blank one of the others


def time_axes(blank_right: bool = True) -> tuple[uplot.Axis, ...]:
    """Seconds since the segment's start below, room for "100,000" on the left, and a blank
    right axis as wide as the ESS plot's Σ 1/ESS, so the plots' time axes line up."""
    axes = (uplot.Axis(label="s since the segment's start", space=60), uplot.Axis(size=Y_AXIS_PX))
    if not blank_right:
        return axes
    blank = uplot.Axis(side=1, size=RIGHT_AXIS_PX, label=" ", stroke="rgba(0,0,0,0)",
                       grid=uplot.Axis_Grid(show=False), ticks=uplot.Axis_Ticks(show=False))
    return (*axes, blank)


def segment_scale(span_s: float) -> dict[str, uplot.Scale]:
    """The x axis fixed to [0, span_s]."""
    hi = max(float(span_s), 1.0)
    return {"x": uplot.Scale(time=False, auto=False, range=(0.0, hi), min=0.0, max=hi)}


def ess_scales(span_s: float, d_top: float | None = None) -> dict[str, uplot.Scale]:
    """The ESS plot's: the segment's time, and Σ 1/ESS on the right over [0, d_top] (None:
    the axis a run starts with)."""
    top = depletion_top(0.0) if d_top is None else d_top
    return {**segment_scale(span_s), "D": uplot.Scale(auto=False, range=(0.0, top))}


def depletion_top(d_last: float) -> float:
    """The right axis' top: 1, 2 or 5 times a power of ten, at least twice the threshold and
    a tenth above Σ 1/ESS (the axis changes only when the run outgrows it)."""
    return round_up_125(max(2 * DEPLETION, 1.1 * float(d_last)))


def add_ess_plot(gui: viser.GuiApi, span_s: float) -> viser.GuiUplotHandle:
    """The ESS plot (5 series: t, ESS, N, Σ 1/ESS, the threshold), empty."""
    series = (uplot.Series(label="t (s)"),
              uplot.Series(label="ESS", stroke="#1f77b4", width=2),
              uplot.Series(label="N", stroke="#888888", dash=(4.0, 4.0)),
              uplot.Series(label="Σ 1/ESS", stroke="#ff7f0e", scale="D", width=2),
              uplot.Series(label=f"{DEPLETION:g}: too few above", stroke="#d62728", scale="D",
                           dash=(2.0, 3.0)))
    right = uplot.Axis(scale="D", side=1, label="Σ 1/ESS", size=RIGHT_AXIS_PX, space=40,
                       grid=uplot.Axis_Grid(show=False))
    return add_uplot(gui, data=(np.zeros(1),) * 5, series=series,
                     title="Effective sample size 1/Σw²; right: Σ 1/ESS so far",
                     scales=ess_scales(span_s), axes=(*time_axes(False), right),
                     aspect=2.0)
