"""Does the segment separate m and η? When it does not, the prior says where on the ridge.

A heavier aircraft with more thrust climbs like a lighter one with less: one segment's data fix
a ridge in (m, η), and how far along it they rule anything out depends on how much its speed
and altitude change (the induced drag, ∝ m²/ρv², weighs differently against the thrust). The
test (a choice; neither paper has one) reads the segment posterior without the kernel
(``core.mass.segment_posterior``): its profile likelihood over the mass, the best η at each
mass. The masses within ``PROFILE_DROP`` = 1.92 nats of its maximum (the 95 % profile
likelihood interval of one parameter: χ²₁(0.95)/2) fit the data about as well; when they span
``UNSEPARATED_SHARE`` = half of OEW–MTOW or more, the segment does not separate m and η, and
the answer's place on the ridge comes from the prior (eq. 27's band of η, or the take-off
band), not from the data.

Measured on the bundled flights (docs/models/mass.md): the take-off segments (16–31 s) fit
every mass from OEW to MTOW (share 1.00); the longest climbs 0.32 (``sample.csv``), 0.72 (QAR
A320) and 1.00 (fuelflow A320).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from core.mass.params import FilterParams, Observation
from core.mass.segment_posterior import SegmentPosterior, segment_posterior

PROFILE_DROP = 1.92  # nats: χ²₁(0.95) / 2
UNSEPARATED_SHARE = 0.5  # of OEW–MTOW
MASSES = 24  # grid masses of the posterior read when none is given (about 0.1–0.3 s)


@dataclass(frozen=True)
class Separation:
    """How much of OEW–MTOW fits the segment's data about as well (module rule)."""

    separated: bool
    share: float  # of the grid's masses, within PROFILE_DROP of the profile's maximum
    lowest_kg: float  # the lightest and heaviest of them
    highest_kg: float
    segment_s: float

    def note(self) -> str:
        """One line for the summary and the Mass tab ("" when the segment separates them)."""
        if self.separated:
            return ""
        return (f"the {self.segment_s:.0f}-s segment does not separate m and η: masses "
                f"{self.lowest_kg:,.0f}–{self.highest_kg:,.0f} kg ({100 * self.share:.0f} % of "
                f"OEW–MTOW) fit its data within {PROFILE_DROP} nats along the m–η ridge, so "
                "where the answer sits on the ridge comes from the prior (eq. 27's band of η), "
                "not from the data")

    def short(self) -> str:
        """:meth:`note` in a line of the Mass tab ("" when the segment separates them)."""
        if self.separated:
            return ""
        return (f"the {self.segment_s:.0f}-s segment does not separate m and η: the prior "
                "places the answer on the dashed ridge")

    def to_json(self) -> dict[str, object]:
        return {"separated": self.separated, "share_of_mass_range": self.share,
                "masses_fitting_kg": [self.lowest_kg, self.highest_kg],
                "profile_drop_nats": PROFILE_DROP, "unseparated_share": UNSEPARATED_SHARE}


def separation_of(post: SegmentPosterior, segment_s: float) -> Separation | None:
    """The module's rule on a segment posterior (None when no node has a finite likelihood)."""
    ll = np.where(np.isfinite(post.log_likelihood), post.log_likelihood, -np.inf)
    profile = ll.max(axis=1)
    if not np.isfinite(profile.max()):
        return None
    within = profile >= profile.max() - PROFILE_DROP
    share = float(np.mean(within))
    m = post.masses_kg
    half = 0.5 * float(m[1] - m[0]) if m.size > 1 else 0.0  # the grid's cells, edge to edge
    return Separation(share < UNSEPARATED_SHARE, share, float(m[within].min()) - half,
                      float(m[within].max()) + half, float(segment_s))


def segment_separation(observations: Sequence[Observation], params: FilterParams
                       ) -> Separation | None:
    """The rule on a segment's observations (None with fewer than two, or no finite
    likelihood)."""
    if len(observations) < 2:
        return None
    return separation_of(segment_posterior(observations, params, MASSES),
                         observations[-1].t - observations[0].t)
