"""The Learn tab's lesson on consistency: what NIS and evidence say, with the current numbers.

The numbers are read from the core's results (a ``WindEstimate``'s innovations,
``core.wind.consistency``; the particle filter's snapshots, ``core.mass.consistency``).
The predict-then-reveal questions' answers are checked by tests that run the core.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from viz_app.shared.consistency_figures import (
    innovations_of,
    mass_consistency_history,
    window_numbers,
)
from viz_app.tabs.learn.lessons import Question
from viz_app.tabs.learn.lessons.mathml import frac, math, mi, mn, mo, paren, row, sub, subsup, sup

STAGE = "consistency"
STAGE_LABEL = "consistency: NIS and evidence"  # the Learn tab's stage: its questions' stage
LOG = mi("log", normal=True)

NIS = math(row(mi("NIS", normal=True), mo("="), sup(mi("e"), mi("T")), sup(mi("S"), mn(-1)),
               mi("e"), mo("∼"), sub(sup(mi("χ"), mn(2)), mi("m"))), block=True)
S_EQ = math(row(mi("S"), mo("="), mi("C"), mi("P"), sup(mi("C"), mi("T")), mo("+"), mi("R")),
            block=True, label="(13)")
LOGLIK = math(row(LOG, mi("L"), mo("="), mo("∑"), LOG, mi("N", normal=True),
                  paren(row(mi("e"), mo(";"), mn(0), mo(","), mi("S")))), block=True)
EVIDENCE = math(row(LOG, mi("p̂"), paren(row(sub(mi("y"), mi("t")), mo("|"),
                                                  sub(mi("y"), row(mn(1), mo(":"),
                                                                   row(mi("t"), mo("−"),
                                                                       mn(1)))))),
                    mo("="), LOG, mo("∑"),
                    subsup(mi("w"), row(mi("t"), mo("−"), mn(1)), mi("i")),
                    mi("p"), paren(row(sub(mi("y"), mi("t")), mo("|"),
                                       subsup(mi("x"), mi("t"), mi("i"))))), block=True)
INSIDE = math(row(mn("0.025"), mo("≤"), frac(mn(1), mi("N")), mo("∑"), mi("Φ"),
                  paren(row(frac(row(sub(mi("y"), mi("j")), mo("−"), sub(mi("h"), mi("j"))),
                                 sub(mi("σ"), mi("j"))))), mo("≤"), mn("0.975")), block=True)


def _wind_numbers(est: Any, t_now: float | None) -> str:
    inn = innovations_of(est)
    if not inn:
        return "*Wind numbers not available: no wind estimate yet.*"
    lines = []
    total = 0.0
    for name, i in inn.items():
        s = i.summary()
        total += s.log_likelihood
        recent = None if t_now is None else window_numbers(i, np.floor(t_now - est.t0))
        now = ("" if recent is None else f"; over the last 5 minutes NIS/m = "
               f"**{recent[0]:.2f}**, {100 * recent[1]:.0f} % inside")
        lines.append(f"- {name} filter: NIS/m = **{s.nis_mean:.2f}** over {s.n_seconds:,} "
                     f"seconds, **{100 * s.nis_inside_95:.0f} %** inside the band{now}.")
    st = est.settings
    verdict = _verdict(np.mean([i.summary().nis_mean for i in inn.values()]))
    return (f"With R_alt = {st.r_alt:g} (m/s)², α = {st.alpha:g} per NM and Q = {st.q:g}:\n\n"
            + "\n".join(lines) + f"\n\nLog-likelihood of these settings: **{total:,.1f}**. "
            + verdict)


def _verdict(nis_mean: float) -> str:
    if nis_mean > 1.5:
        return ("NIS/m is well above 1: the innovations are larger than S says, so the filter "
                "is overconfident (R or Q too small).")
    if nis_mean < 0.67:
        return ("NIS/m is well below 1: the innovations are smaller than S says, so the "
                "filter is too cautious (R or Q too large).")
    return "NIS/m is near 1: the spread the filter claims matches its innovations."


def _mass_numbers(snapshots: Sequence[Any] | None, upto: int,
                  evidence: Mapping[str, Mapping[str, Any]] | None, model: str | None) -> str:
    if not snapshots:
        return "*Mass numbers not available: the particle filter has not run.*"
    h = mass_consistency_history(list(snapshots), upto)
    if h["t"].size < 2:
        return "*Mass numbers: only the initial cloud so far (it is not weighed).*"
    cov = h["inside_running"][-1]
    cov_txt = "–" if not np.isfinite(cov) else f"{100 * cov:.0f} %"
    text = (f"After {h['t'][-1]:.0f} s of climb{f' with {model}' if model else ''}: log "
            f"evidence **{h['log_evidence'][-1]:,.1f}**, **{cov_txt}** of the observation "
            "components inside their predictive 95 % interval.")
    if np.isfinite(cov) and cov < 0.85:
        text += " Far below 95 %: the assumed noise is too small for this flight."
    elif np.isfinite(cov) and cov > 0.995:
        text += " Nearly all inside: the assumed noise may be larger than the data's."
    if evidence:
        best = max(evidence, key=lambda n: evidence[n]["log_evidence"])
        text += ("\n\nEvidence of the four models on the same data and seed: "
                 + ", ".join(f"{n} {v['log_evidence']:,.1f}" for n, v in evidence.items())
                 + f". The data favour **{best}**.")
    return text


def consistency_lesson(est: Any = None, t_now: float | None = None,
                       snapshots: Sequence[Any] | None = None, upto: int = -1,
                       evidence: Mapping[str, Mapping[str, Any]] | None = None,
                       model: str | None = None) -> str:
    """Markdown (with MathML) of the lesson, with the current numbers of both filters."""
    if snapshots and upto < 0:
        upto = len(snapshots) - 1
    return f"""### Consistency: can the filter's own uncertainty be believed?

A filter reports not only an estimate but how sure it is. Whether that claim holds can be
checked on the data themselves, without knowing the truth.

#### Wind: the normalised innovation squared

Each second with m reports the innovation e = y − C x̂ (eq. 9) should be a draw from
N(0, S), with

{S_EQ}

Then

{NIS}

so NIS/m averages 1, and NIS lies inside its two-sided 95 % χ² band in 95 % of the seconds.
The sum of the innovations' log densities is the likelihood of the noise settings, what
"Tune from data" maximises for reported (AMDAR-style) winds:

{LOGLIK}

It counts each report's error as new. A Mode-S-derived wind's error (the aircraft's heading
and airspeed offsets) lasts for its whole track, and there the likelihood prefers a profile
that chases every aircraft. For those winds "Tune from data" minimises instead the error of
predicting aircraft left out of the profile.

{_wind_numbers(est, t_now)}

#### Mass: evidence and predictive coverage

Before each update the particle cloud predicts the next observation. The mean weight the
observation gives the particles is the probability the model gave the data it saw:

{EVIDENCE}

Summed over the climb this is the log evidence of the noise model: the four models n1–n4,
run on the same data and seed, can be ranked by it ("Noise model: evidence" picks the
highest). The predictive check asks, per component, whether the observation fell inside the
central 95 % of what the cloud predicted:

{INSIDE}

{_mass_numbers(snapshots, upto, evidence, model)}
"""


def consistency_questions() -> list[Question]:
    """Predict-then-reveal questions on consistency (answers checked by tests on the core)."""
    return [
        Question("R halved (R_alt and α both halved): does the wind filter's NIS go up or "
                 "down?", ["Up", "Down", "It stays the same"], 0,
                 "NIS = eᵀS⁻¹e with S = CPCᵀ + R (eq. 13): a smaller R makes S smaller while "
                 "the innovations hardly change, so NIS grows. Above 1 per report, the filter "
                 "claims more certainty than its innovations show.", stage=STAGE_LABEL),
        Question("The particle filter assumes n1 on a flight with n3's noise. How many "
                 "observation components fall inside the predictive 95 % interval?",
                 ["About 95 %", "Far fewer than 95 %", "Nearly all"], 1,
                 "The cloud predicts the observations with n1's small σ (eq. 28), but they "
                 "scatter with n3's: most fall outside, and the log evidence is far lower than "
                 "with n3.", stage=STAGE_LABEL),
        Question("You run n1–n4 with the same seed on a flight whose noise is n2. Which has "
                 "the highest log evidence?", ["n1: the sharpest model", "n2",
                                               "n4: the widest model covers everything"], 1,
                 "Too narrow a model pays for every observation outside its spread; too wide "
                 "a model pays for the normalising constant −½ log(2πσ²) of eq. 39 on every "
                 "component. The evidence is highest near the true noise.", stage=STAGE_LABEL),
    ]


__all__ = ["STAGE", "STAGE_LABEL", "consistency_lesson", "consistency_questions"]
