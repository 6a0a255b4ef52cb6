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

Where the segment was chosen automatically and is not the take-off's, the whole climb's
posterior (``core.mass.climb_posterior``) answers in the segment posterior's place when its
pieces agree (:func:`climb_answers`: two pieces or more, p(σ_piece ≤ ``AGREE_SIGMA`` | y) at
least ``AGREE_SHARE``). Measured on ten-minute climbs first seen in the air that no choice was
made on (``scripts/evaluate_in_air.py --duration 600 --whole``, seeds 2040–2044: openap's
engine, then drawn from the prior with τ ≠ 1, three and six types, 126 climbs): mean |error|
3.0, 3.4, 3.0, 6.7 and 7.2 % against the segment posterior's 4.6, 5.1, 3.4, 9.7 and 8.0 %,
±2σ covering as often (125 of 126 both); with four minutes (two pieces, seeds 2045–2046, 36
climbs) about as near, 5.4 and 3.4 % against 6.0 and 3.1 %. On the recorded A320s the pieces
disagree (the evidence puts σ_piece at 0.045 and 0.08: openap's thrust lapse is off for their
engines), so the segment posterior answers there.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC, datetime

ANSWERS = ("auto", "filter", "posterior")
POSTERIOR = "segment posterior"
FILTER = "particle filter"
CLIMB = "whole climb posterior"
AGREE_SIGMA = 0.01  # σ_piece at most this: the thrust model's error the same along the climb
AGREE_SHARE = 0.5  # p(σ_piece ≤ AGREE_SIGMA | y) at least this: the whole climb answers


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


def climb_may_answer(answer: str, segment_setting: str, segment_choice: str,
                     segment_given: bool = False) -> bool:
    """Whether the whole climb's posterior is asked whether it answers (module docstring):
    ``answer`` auto, the segment chosen automatically (``segment_setting`` auto, none given)
    and not the take-off's."""
    return (answer == "auto" and segment_setting == "auto" and not segment_given
            and segment_choice != "takeoff")


def agreement(piece_error_weights: Mapping[float, float]) -> float:
    """p(σ_piece ≤ ``AGREE_SIGMA`` | y): how sure the climb's evidence is that its pieces
    agree."""
    return float(sum(p for s, p in piece_error_weights.items() if s <= AGREE_SIGMA))


def climb_answers(piece_error_weights: Mapping[float, float], pieces: int) -> bool:
    """Whether the whole climb's posterior answers in the segment posterior's place (module
    docstring): two pieces or more, and its evidence says they agree."""
    return pieces >= 2 and agreement(piece_error_weights) >= AGREE_SHARE


def climb_why(piece_error_weights: Mapping[float, float], pieces: int) -> str:
    """Why the whole climb answers or not, a few words."""
    share = agreement(piece_error_weights)
    if pieces < 2:
        return "one piece of climb: the segment posterior answers"
    verb = "agree" if share >= AGREE_SHARE else "disagree"
    return (f"no take-off segment, the climb's {pieces} pieces {verb}: "
            f"p(σ_piece ≤ {AGREE_SIGMA:g}) {share:.2f}")


def utc_clock(t: float) -> str:
    """HH:MM:SS (UTC) of unix s ``t``: the time a whole climb's mass is at."""
    return datetime.fromtimestamp(t, UTC).strftime("%H:%M:%S")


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
