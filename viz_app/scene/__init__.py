"""The 3-D terminal area: geometry helpers, runway estimate, traffic at a time, and the scene.

Scene frame: x east, y north, z up. Horizontal unit 1 NM; vertical 1 unit per 1,000 ft, i.e.
altitudes are exaggerated ×6.1 (a 10,000 ft profile over a 40 NM area would be a sliver).
"""

from viz_app.scene.geometry import KFT_PER_UNIT, to_scene
from viz_app.scene.terminal import TerminalScene

__all__ = ["KFT_PER_UNIT", "TerminalScene", "to_scene"]
