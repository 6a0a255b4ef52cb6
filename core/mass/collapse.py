"""Is the particle cloud collapsed? Then its ± is not an uncertainty, and the answer says so.

A particle filter whose weights rest on a few particles at the end of its segment reports the
spread of those few (and of the kernel's jitter around them) as its σ: m = 67,641 ± 43 kg
where runs with other seeds differ by thousands of kg. The rules (choices; neither paper has
one), either of which makes the cloud **collapsed**:

- **Few particles at the end.** The effective sample size ESS = 1/Σw² is under
  ``COLLAPSE_ESS`` = 20 particles at the last step, or in more than half of the last
  ``RECENT_STEPS`` = 10 steps.
- **Too few particles for the segment** (depletion). Each step weighs the cloud with an ESS
  of its N; a static m, η keeps what that step's sampling got wrong, a Monte-Carlo error of
  about Var/ESS in the mean, and these add up over the segment: D = Σₖ 1/ESSₖ is the answer's
  Monte-Carlo variance in units of its posterior variance, to first order. The cloud is
  collapsed when D > ``DEPLETION`` = 0.1, a Monte-Carlo error of a third of the ± by that
  count; measured, such runs lose their spread as well and lie much further from the truth
  than their ± says (``docs/models/mass_evaluation.md``, "A cloud too small for its
  segment": over seeds, flights, types and 1,000–100,000 particles, ±2σ covered 98 % of the
  held-out runs under the threshold and 53 % of those over it). D falls as 1/N, so the note
  names the particle count that would bring it under the threshold.

A collapsed run is not called converged, and its predictive coverage is not reported as a
fit; the note says what to do: more particles, a larger noise model (n3, n4) or a longer
segment (the first rule), or how many particles (the second).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from core.mass.misfit import Misfit

COLLAPSE_ESS = 20.0
RECENT_STEPS = 10
DEPLETION = 0.1  # Σ 1/ESS over the run's steps (module docstring)


@dataclass(frozen=True)
class Collapse:
    """The ESS at the end of a run and whether the cloud collapsed (module rules)."""

    collapsed: bool
    ess_last: float
    low_recent: int  # of the last ``recent`` steps, those with ESS under COLLAPSE_ESS
    recent: int
    n: int  # particles
    depletion: float = 0.0  # D = Σ 1/ESS over the run's steps

    @property
    def few_at_end(self) -> bool:
        """The first rule: few particles carry the weight at the end."""
        return bool(self.ess_last < COLLAPSE_ESS or self.low_recent > self.recent / 2)

    @property
    def particles_needed(self) -> int:
        """The particle count that would bring D under DEPLETION (D ∝ 1/N), rounded up to 1,
        2 or 5 times a power of ten."""
        need = self.n * self.depletion / DEPLETION
        return self.n if not math.isfinite(need) or need <= self.n else int(round_up_125(need))

    def note(self) -> str:
        """One line for the summary and the Mass tab ("" when not collapsed)."""
        if not self.collapsed:
            return ""
        if self.few_at_end:
            return (f"collapsed cloud: ESS {self.ess_last:,.0f} of {self.n:,} at the last "
                    f"step, under {COLLAPSE_ESS:.0f} in {self.low_recent} of the last "
                    f"{self.recent} steps, so the ± is not an uncertainty: use more particles, "
                    "a larger noise model (n3, n4) or a longer segment")
        return (f"collapsed cloud: {self.n:,} particles are too few for this segment "
                f"(Σ 1/ESS {self.depletion:.2f}, over {DEPLETION:g}), so the ± is not an "
                "uncertainty: use " + (f"{self.particles_needed:,} particles or more"
                                       if self.particles_needed > self.n else "more particles"))

    def short(self) -> str:
        """The note in two lines of the Mass tab's status, whose line above gives N."""
        if self.collapsed and not self.few_at_end:
            more = (f"{self.particles_needed:,} or more" if self.particles_needed > self.n
                    else "more")
            return (f"collapsed cloud: too few particles for this segment (Σ 1/ESS "
                    f"{self.depletion:.2f} > {DEPLETION:g}), so the ± is not an uncertainty: "
                    f"use {more}")
        return self.note()

    def to_json(self) -> dict[str, object]:
        return {"collapsed": self.collapsed, "ess_last": self.ess_last,
                "low_ess_steps": self.low_recent, "of_last_steps": self.recent,
                "ess_threshold": COLLAPSE_ESS, "depletion": self.depletion,
                "depletion_threshold": DEPLETION,
                "particles_needed": self.particles_needed if self.collapsed else None}


def round_up_125(x: float) -> float:
    """The smallest 1, 2 or 5 times a power of ten at or above ``x`` (> 0)."""
    scale = 10.0 ** math.floor(math.log10(x))
    return next(k * scale for k in (1, 2, 5, 10) if k * scale >= x)


def depletion(ess: Sequence[float] | np.ndarray) -> np.ndarray:
    """D = Σ 1/ESS up to each step (the second rule's; an ESS is at least 1)."""
    return np.cumsum(1.0 / np.maximum(np.asarray(ess, dtype=float), 1.0))


def warning_of(collapse: Collapse | None, misfit: Misfit | None, short: bool = False) -> str:
    """Why the ± is not an uncertainty, one line ("" when none): a cloud with few particles at
    the end, else a model that does not fit (``core.mass.misfit``; before a cloud too small for
    its segment, since more particles do not mend a model), else that cloud. ``short``: the
    Mass tab's forms."""
    if misfit is not None and misfit.misfit and not few_at_end(collapse):
        return misfit.short() if short else misfit.note()
    if collapse is None:
        return ""
    return collapse.short() if short else collapse.note()


def few_at_end(collapse: Collapse | None) -> bool:
    """Whether ``collapse`` is one by the first rule (None: no run, no collapse)."""
    return collapse is not None and collapse.few_at_end


def collapse_of(ess: Sequence[float], n: int) -> Collapse:
    """The module's rules on a run's ESS per step (``n`` particles); the ESS of the initial,
    equally weighted cloud (n) may be included: it adds 1/n to D."""
    e = np.asarray(ess, dtype=float)
    if e.size == 0:
        return Collapse(False, float("nan"), 0, 0, n)
    last = e[-RECENT_STEPS:]
    low = int(np.count_nonzero(last < COLLAPSE_ESS))
    d = float(depletion(e)[-1])
    few = bool(e[-1] < COLLAPSE_ESS or low > last.size / 2)
    collapsed = few or not d <= DEPLETION  # NaN: collapsed
    return Collapse(collapsed, float(e[-1]), low, int(last.size), n, d)
