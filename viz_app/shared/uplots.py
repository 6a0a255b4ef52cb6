"""Every uPlot of the app through one door, so each reads the same at 1366×768: a legend of the
series' labels and colours (``live=False``: no "--" values while the pointer is elsewhere) and
room above and right of the plot for the top and last tick labels."""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
import viser.uplot as up

LEGEND = up.Legend(show=True, live=False)
PADDING = (14, 16, 0, 8)  # px: top, right, bottom, left (uPlot's order)


def add_uplot(gui: viser.GuiApi, data: tuple[np.ndarray, ...], series: tuple[up.Series, ...],
              **kw: Any) -> viser.GuiUplotHandle:
    """``gui.add_uplot`` with the app's legend and padding unless given."""
    kw.setdefault("legend", LEGEND)
    kw.setdefault("padding", PADDING)
    return gui.add_uplot(data, series, **kw)
