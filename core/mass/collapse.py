"""Is the particle cloud collapsed? Then its ± is not an uncertainty, and the answer says so.

A particle filter whose weights rest on a few particles at the end of its segment reports the
spread of those few (and of the kernel's jitter around them) as its σ: m = 67,641 ± 43 kg
where runs with other seeds differ by thousands of kg. The rule (a choice; neither paper has
one): the cloud is **collapsed** when the effective sample size ESS = 1/Σw² is under
``COLLAPSE_ESS`` = 20 particles at the last step, or in more than half of the last
``RECENT_STEPS`` = 10 steps. A collapsed run is not called converged, and its predictive
coverage is not reported as a fit; the note says what to do: more particles, a larger noise
model (n3, n4), or a longer segment.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

COLLAPSE_ESS = 20.0
RECENT_STEPS = 10


@dataclass(frozen=True)
class Collapse:
    """The ESS at the end of a run and whether the cloud collapsed (module rule)."""

    collapsed: bool
    ess_last: float
    low_recent: int  # of the last ``recent`` steps, those with ESS under COLLAPSE_ESS
    recent: int
    n: int  # particles

    def note(self) -> str:
        """One line for the summary and the Mass tab ("" when not collapsed)."""
        if not self.collapsed:
            return ""
        return (f"collapsed cloud: ESS {self.ess_last:,.0f} of {self.n:,} at the last step, "
                f"under {COLLAPSE_ESS:.0f} in {self.low_recent} of the last {self.recent} "
                "steps, so the ± is not an uncertainty: use more particles, a larger noise "
                "model (n3, n4) or a longer segment")

    def to_json(self) -> dict[str, object]:
        return {"collapsed": self.collapsed, "ess_last": self.ess_last,
                "low_ess_steps": self.low_recent, "of_last_steps": self.recent,
                "ess_threshold": COLLAPSE_ESS}


def collapse_of(ess: Sequence[float], n: int) -> Collapse:
    """The module's rule on a run's ESS per step (``n`` particles)."""
    e = np.asarray(ess, dtype=float)
    if e.size == 0:
        return Collapse(False, float("nan"), 0, 0, n)
    last = e[-RECENT_STEPS:]
    low = int(np.count_nonzero(last < COLLAPSE_ESS))
    collapsed = bool(e[-1] < COLLAPSE_ESS or low > last.size / 2)
    return Collapse(collapsed, float(e[-1]), low, int(last.size), n)
