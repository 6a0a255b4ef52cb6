"""The predict-then-reveal questions of the Learn tab (their answers are checked against the
core in the tests)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Question:
    """A "predict what the slider will do" question; ``answer`` indexes ``choices``."""

    prompt: str
    choices: list[str]
    answer: int
    explanation: str

    def reveal(self, picked: int | None) -> str:
        """Markdown feedback for the choice ``picked`` (None: just the answer)."""
        right = self.choices[self.answer]
        if picked is None:
            head = f"Answer: **{right}**."
        elif picked == self.answer:
            head = f"Right: **{right}**."
        else:
            head = f"Not quite: you chose *{self.choices[picked]}*; the answer is **{right}**."
        return f"{head} {self.explanation}"



def wind_questions() -> list[Question]:
    """Predict-the-slider questions for the wind filter (answers checked in the tests)."""
    return [
        Question("You double α (per NM). What happens to the gain K for a report 20 NM from the "
                 "own track?", ["K grows", "K shrinks", "K does not change"], 1,
                 "R = R_alt + α·d (eq. 10) grows by 20 NM × the extra α, so S grows and K = P Cᵀ "
                 "S⁻¹ (eq. 14) shrinks: far reports count less."),
        Question("You raise Q. Between two reports, what does the ±2σ band of the profile do?",
                 ["It narrows", "It widens faster", "It stays the same"], 1,
                 "P(k|k−1) = P(k−1|k−1) + Q every second (eq. 12): a larger Q widens the band "
                 "faster, and the next report then gets a larger gain."),
        Question("With 1000 ft bins, what is C for a report at 1700 ft?",
                 ["[0.6, 0.4] on 1500/2000 ft", "[0.3, 0.7] on 1000/2000 ft",
                  "[0.7, 0.3] on 1000/2000 ft"], 1,
                 "The report lies 700 ft above the 1000 ft bin, 0.7 of the way to 2000 ft: the "
                 "upper bin gets 0.7, the lower 0.3 (eq. 6–7)."),
        Question("You lower R_alt. How far does the estimate move towards a report on the own "
                 "track?", ["Further", "Less far", "Just as far"], 0,
                 "A smaller R makes S smaller and K larger (eq. 13–14), so x moves further "
                 "along the innovation (eq. 15)."),
        Question("No report arrives for a minute. What does the estimated profile do?",
                 ["It drifts back to the power law", "It stays, with a growing band",
                  "It follows the last report's trend"], 1,
                 "A = I: without innovations only P grows by Q each second (eq. 12); the state "
                 "persists."),
    ]


def mass_questions() -> list[Question]:
    """Predict-the-slider questions for the particle filter (answers checked in the tests)."""
    return [
        Question("You switch the noise model from n3 to n1 (assume less noise) on the same "
                 "flight. What happens to the effective sample size?",
                 ["It rises", "It falls", "It does not change"], 1,
                 "Smaller σ in Σ_n makes the likelihood (eq. 39) sharper: fewer particles carry "
                 "the weight. Assuming less noise than there is can trap the cloud (Sun et al., "
                 "V.A)."),
        Question("A particle sits at m = MTOW. Which thrust settings can it take (eq. 27)?",
                 ["Any η in [0.8, 1]", "Only η = 1", "Any η in [0, 1]"], 1,
                 "η_min = 1 − 0.2·(m_max − m)/(m_max − m_min) = 1 at m = m_max."),
        Question("You set the mass kernel σ_k,m ten times larger. What does the mass band do "
                 "late in the climb?", ["It stays wider", "It collapses faster",
                                        "It does not change"], 0,
                 "The kernel (eq. 40) adds spread after every resampling; a larger σ_k,m keeps "
                 "the cloud wider (and its mean noisier)."),
        Question("You raise the particle count from 10k to 100k with the same seed. What "
                 "changes most?", ["The mean moves to a different mass",
                                   "The curves get smoother and runs agree better",
                                   "Nothing visible"], 1,
                 "More particles approximate the same posterior with less Monte-Carlo noise; "
                 "each step costs about ten times more."),
        Question("You switch resampling from multinomial to systematic. What do you expect?",
                 ["A very different estimate", "Slightly less random copy counts, similar "
                                               "estimate", "No resampling at all"], 1,
                 "Both draw copies in proportion to the weights; systematic (and residual) "
                 "resampling only add less randomness to the counts."),
    ]
