"""Which estimate answers: the particle filter or the segment posterior (a documented choice).

The particle filter (Algorithm 1) and the segment posterior without the kernel
(``core.mass.segment_posterior``) read the same segment with the same model and prior. Where
the segment does not separate m and η, the answer's place along the m–η ridge comes from the
prior, and the filter's kernel pulls it further to the middle of eq. 27's band than the
posterior does. Measured on climbs the defaults were not chosen on
(docs/models/mass_evaluation.md, "Climbs first seen in the air"):

- climbs first seen in the air (openap's physics, η anywhere in its band,
  ``scripts/evaluate_in_air.py``): on the 30 the rule was chosen on, the posterior's mean
  |error| 4.5 and 5.3 %, ±2σ covering 30 of 30, the filter's 5.0 and 5.6 %, 26 of 30; on 18
  held out (its seed 2027) 5.3 % and 18 of 18 against 7.4 % and 15 of 18. The filter's error
  is −32 % times the truth's offset from the middle of OEW–MTOW (as a share of it; r = −0.90),
  the posterior's −15 % (r = −0.50);
- recorded A320s first seen in the air (longest climb): the posterior −12.9 and −14.3 %, both
  covered; the filter −10.4 … −16.5 %, 5 of 8 covered;
- recorded take-offs: the filter 1.2 %, 8 of 8 at 100k particles (59 of 60 at one million);
  the posterior +6.8 and +5.4 %.

So ``auto`` lets the filter answer on the take-off segment and the segment posterior on every
other single segment; the filter's answer is kept beside it (:class:`FilterAnswer`), and its
cloud is what the Mass tab shows. ``filter`` and ``posterior`` force one.
"""

from __future__ import annotations

from dataclasses import dataclass

ANSWERS = ("auto", "filter", "posterior")
POSTERIOR = "segment posterior"
FILTER = "particle filter"


def answerer(answer: str, segment_choice: str) -> str:
    """``FILTER`` or ``POSTERIOR`` for the setting ``answer`` on a segment of ``segment_choice``
    (module docstring)."""
    if answer not in ANSWERS:
        raise ValueError(f"unknown answer {answer!r}; known: " + ", ".join(ANSWERS))
    if answer == "auto":
        return FILTER if segment_choice == "takeoff" else POSTERIOR
    return FILTER if answer == "filter" else POSTERIOR


def why(answer: str, segment_choice: str) -> str:
    """Why that estimate answers, a few words."""
    if answer != "auto":
        return f"--answer {answer}"
    return ("the take-off segment: the filter does best there" if segment_choice == "takeoff"
            else "no take-off segment: the segment posterior does best there")


@dataclass(frozen=True)
class FilterAnswer:
    """The particle filter's answer, kept beside the segment posterior's when that answers."""

    mass_kg: float
    mass_std_kg: float
    eta: float
    eta_std: float
    converged_after_s: float | None

    def to_json(self) -> dict[str, float | None]:
        return {"mass_kg": self.mass_kg, "mass_std_kg": self.mass_std_kg, "eta": self.eta,
                "eta_std": self.eta_std, "converged_after_s": self.converged_after_s}
