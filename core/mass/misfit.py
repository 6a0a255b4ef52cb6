"""Does the model fit the segment's data? Otherwise its ± is far narrower than its error.

The predictive coverage (``core.mass.consistency``) is the share of observed components inside
the central 95 % predictive interval of the cloud before each update: about 95 % when the noise
model, the performance model and the data agree. Far fewer means the data lie where the model
does not reach: a noise model too small for the file (n2 on Mode-S decoded from raw frames),
a column in other units (altitude in metres, ground speed in km/h), a track the point-mass
climb does not fly, or a cloud too thin for a tight noise model (n1 at a few thousand
particles). The weights then rest on the few particles nearest the data, and the ±
shrinks to tens of kg while the answer is thousands off: the recorded AFR34ZG take-off as an
A320 under n2 gives 73,841 ± 164 kg with 73 % inside, under n3 (its NACs' model) 71,782 ±
3,087 kg with 99.5 % inside; the sample with its altitude in metres 52,297 ± 5 kg, 50 %.

The rule (a choice; neither paper has one): the model **misfits** when, over at least
``MIN_JUDGED`` observed components, fewer than ``MISFIT_INSIDE`` = 85 % are inside. Fits that
hold measured 90–100 %, broken ones 14–84 % (docs/models/mass.md, "Choices where the paper is
silent"; ``tests/core/mass/test_misfit.py``). The note names the observables farthest outside
and what to try. A collapsed cloud (``core.mass.collapse``) gets its own note instead: its
coverage is not a fit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from core.mass.consistency import INSIDE_HIGH, INSIDE_LOW, StepConsistency
from core.mass.noise import OBSERVABLES

MISFIT_INSIDE = 0.85
MIN_JUDGED = 40  # observed components: 8-10 s of a climb
NAMED = 3  # observables the note names at most
WORDS = {"x_m": "east position", "y_m": "north position", "z_m": "altitude",
         "vgx_ms": "ground velocity east", "vgy_ms": "ground velocity north",
         "vz_ms": "vertical rate", "vwx_ms": "wind east", "vwy_ms": "wind north"}


@dataclass(frozen=True)
class Misfit:
    """The share inside the predictive 95 % interval, over all and per observable."""

    misfit: bool
    inside: float | None  # over every observed component; None: none observed
    judged: int  # observed components
    by_observable: dict[str, float]  # OBSERVABLES name -> share inside (observed ones only)

    def worst(self) -> list[tuple[str, float]]:
        """The observables under ``MISFIT_INSIDE``, farthest outside first (``NAMED`` at most)."""
        low = sorted((v, k) for k, v in self.by_observable.items() if v < MISFIT_INSIDE)
        return [(k, v) for v, k in low[:NAMED]]

    def note(self) -> str:
        """One line for the summary and the Mass tab ("" when the model fits)."""
        if not self.misfit or self.inside is None:
            return ""
        worst = ", ".join(f"{WORDS[k]} {100 * v:.0f} %" for k, v in self.worst())
        return (f"the model does not fit this segment's data: {100 * self.inside:.0f} % of "
                "observations inside the predictive 95 % interval (about 95 % when it fits"
                + (f"; inside: {worst}" if worst else "") + "), so the ± is far narrower than "
                "the error: try more particles or a larger noise model (n3, n4 or evidence), and "
                "check the file's units and the aircraft type")

    def short(self) -> str:
        """The note in two lines of the Mass tab's status ("" when the model fits)."""
        if not self.misfit or self.inside is None:
            return ""
        worst = "".join(f", {WORDS[k]} {100 * v:.0f} %" for k, v in self.worst()[:1])
        return (f"the model does not fit its data ({100 * self.inside:.0f} % inside{worst}), so "
                "the ± is too narrow: check the units, the particles, the noise model")

    def to_json(self) -> dict[str, object]:
        return {"misfit": self.misfit, "inside_95": self.inside, "judged": self.judged,
                "by_observable": self.by_observable, "threshold": MISFIT_INSIDE,
                "min_judged": MIN_JUDGED}


def misfit_of(steps: Sequence[StepConsistency]) -> Misfit:
    """The module's rule on a run's per-step PIT (``StepConsistency.pit``)."""
    if not steps:
        return Misfit(False, None, 0, {})
    pit = np.stack([np.asarray(s.pit, dtype=float) for s in steps])  # (steps, 8)
    seen = np.isfinite(pit)
    with np.errstate(invalid="ignore"):
        inside = seen & (pit >= INSIDE_LOW) & (pit <= INSIDE_HIGH)
    judged = int(seen.sum())
    if judged == 0:
        return Misfit(False, None, 0, {})
    share = float(inside.sum() / judged)
    per = {name: float(inside[:, j].sum() / seen[:, j].sum())
           for j, name in enumerate(OBSERVABLES) if seen[:, j].any()}
    return Misfit(judged >= MIN_JUDGED and share < MISFIT_INSIDE, share, judged, per)
