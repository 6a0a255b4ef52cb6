"""The scene's legend, a folder of the panel: what each colour and shape of the 3-D view means.

The swatches are made by the scene's own colour functions (:mod:`viz_app.scene.geometry`) and
constants (:mod:`viz_app.scene.terminal`), so the legend cannot drift from what is drawn. The
wind convention is said once, the same way as in the plots: the profile plot gives the
direction the wind blows *from*; the scene's arrows point where it blows *to*.
"""

from __future__ import annotations

import numpy as np
import viser

from viz_app.scene.geometry import altitude_rgb, ramp_rgb
from viz_app.scene.terminal import (
    OWN_RGB,
    REPORT_WINDOW_S,
    TARGET_RGB,
    TRACK_TOP_FT,
    UNCERTAIN_MS,
)

ALTITUDES_FT = (0, 2000, 4000, 7000, 10000)
SIGMAS_MS = (0.0, UNCERTAIN_MS / 2, UNCERTAIN_MS)


def _swatch(rgb: tuple[int, int, int] | np.ndarray, text: str) -> str:
    r, g, b = (int(c) for c in rgb)
    return (f'<span style="display:inline-block;width:0.9em;height:0.9em;margin:0 0.3em 0 0.6em;'
            f'vertical-align:-0.1em;background:rgb({r},{g},{b})"></span>{text}')


def legend_html() -> str:
    """The legend as HTML (viser's markdown takes inline HTML)."""
    alt = "".join(_swatch(c, f"{a:,} ft") for a, c in
                  zip(ALTITUDES_FT, altitude_rgb(np.array(ALTITUDES_FT)), strict=True))
    sig = "".join(_swatch(c, f"{s:g} m/s") for s, c in
                  zip(SIGMAS_MS, ramp_rgb(np.array(SIGMAS_MS) / UNCERTAIN_MS), strict=True))
    return (
        "<b>Start here:</b> press Play; watch the column of arrows over the station settle as "
        "reports arrive; the Learn tab explains each step.<br>"
        f"<b>Tracks</b> below {TRACK_TOP_FT:,.0f} ft, coloured by altitude:{alt}<br>"
        f"{_swatch(OWN_RGB, 'own track')} {_swatch(TARGET_RGB, 'mass target')} "
        "(other aircraft in their altitude colour)<br>"
        f"<b>Report arrows</b> (last {REPORT_WINDOW_S:.0f} s) point where the wind blows "
        "<i>to</i>; the plots give the direction it blows <i>from</i>.<br>"
        f"<b>Profile column</b>: one arrow per altitude bin, coloured by its 2σ speed "
        f"uncertainty:{sig} and above; the radial bar is speed ± 2σ, the arc direction ± 2σ.<br>"
        "<b>Scale</b>: x east and y north in NM, height in thousands of feet (rings every "
        "10 NM).")


def add_legend(gui: viser.GuiApi) -> viser.GuiHtmlHandle:
    with gui.add_folder("Scene legend", expand_by_default=False):
        return gui.add_html(legend_html())
