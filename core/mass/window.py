"""A user's choice of climb segment: absolute unix seconds, or seconds since the first report.

The form is explicit, never guessed from the size of the numbers: ``viz-app estimate --segment
1717243260,1717243380`` is absolute, ``--segment +60,+180`` is relative to the target's first
report (see :func:`viz_app.commands.mass.parse_segment`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from core.errors import ParameterError


@dataclass(frozen=True)
class SegmentWindow:
    """[t0, t1] in s: unix seconds, or (``relative``) seconds since the aircraft's first report."""

    t0: float
    t1: float
    relative: bool = False

    def __post_init__(self) -> None:
        t0, t1 = f"{self.t0:.10g}", f"{self.t1:.10g}"
        if not (math.isfinite(self.t0) and math.isfinite(self.t1)):
            raise ParameterError(f"segment {t0},{t1}: both ends must be numbers")
        if not self.t1 > self.t0:
            raise ParameterError(f"segment end {t1} must be after its start {t0}")
        if self.relative and self.t0 < 0:
            raise ParameterError(f"segment start {t0}: a relative start is at least 0 s")

    def absolute(self, first_report_s: float) -> tuple[float, float]:
        """(t0, t1) in unix seconds for an aircraft first seen at ``first_report_s``."""
        if self.relative:
            return first_report_s + self.t0, first_report_s + self.t1
        return self.t0, self.t1

    def __str__(self) -> str:
        if self.relative:
            return f"+{self.t0:.10g},+{self.t1:.10g}"
        return f"{self.t0:.10g},{self.t1:.10g}"
