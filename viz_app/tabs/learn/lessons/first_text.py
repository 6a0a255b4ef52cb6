"""The numbers of the first wind lessons (one bin, two bins and C) and of the covariance lesson, as
Markdown: read from :mod:`viz_app.tabs.learn.lessons.first_steps` (the core's
``predict``/``update``) and from the current second's snapshot."""

from __future__ import annotations

import numpy as np

from core.wind import WindEstimate, WindSnapshot
from viz_app.tabs.learn.lessons.first_steps import (
    LessonNumbers,
    negative_gains,
    scalar_steps,
    two_bin_snapshots,
)
from viz_app.tabs.learn.lessons.mathml import fmt, frac, math, mi, mn, mo, row, sup


def one_bin_numbers(n: LessonNumbers) -> str:
    """The first two seconds worked by hand, and where the gain settles."""
    steps = scalar_steps(n)
    a, b = steps[0], steps[1]
    minus = sup(mi("P"), mo("−"))
    lines = [
        f"Your numbers: P₀ = {fmt(n.p0)}, Q = {fmt(n.q)}, R = {fmt(n.r)} (m/s)², the estimate "
        f"starts at x₀ = {fmt(n.x0)} m/s and every second a report says y = {fmt(n.report)} m/s.",
        "**Second 1.** Predict: "
        + math(minus, mo("="), mn(n.p0), mo("+"), mn(n.q), mo("="), mn(a.p_prior, 4))
        + ". Gain: "
        + math(mi("K"), mo("="), frac(mn(a.p_prior, 4), row(mn(a.p_prior, 4), mo("+"), mn(n.r))),
               mo("="), mn(a.gain, 4))
        + f". Update: x = {fmt(a.x_prior)} + {fmt(a.gain, 4)}·({fmt(n.report)} − "
          f"{fmt(a.x_prior)}) = {fmt(a.x, 4)} m/s, P = (1 − {fmt(a.gain, 4)})·"
          f"{fmt(a.p_prior, 4)} = {fmt(a.p, 4)}.",
        f"**Second 2.** P⁻ = {fmt(a.p, 4)} + {fmt(n.q)} = {fmt(b.p_prior, 4)}, "
        f"K = {fmt(b.gain, 4)}, e = {fmt(b.innovation, 4)} m/s, x = {fmt(b.x, 4)} m/s, "
        f"P = {fmt(b.p, 4)}.",
    ]
    last = steps[-1]
    lines.append(
        f"After {len(steps)} reports K = {fmt(last.gain, 3)} and ±2σ = ±"
        f"{fmt(2 * np.sqrt(last.p), 3)} m/s. The first gain follows P₀; later ones follow "
        "Q and R: Q widens the band every second and R sets how far each report narrows it.")
    return "\n\n".join(lines)


def two_bin_numbers(n: LessonNumbers) -> str:
    """C of a report between two bins, its gains, and the correlation it leaves in P."""
    first, second = two_bin_snapshots(n)
    c0, c1 = (float(v) for v in first.C[0])
    k0, k1 = (float(v) for v in first.K[:, 0])
    p01 = float(first.P[0, 1])
    g0, g1 = (float(v) for v in second.K[:, 0])
    h = n.report_alt_ft
    lines = [
        f"Bins at 0 and 500 ft. A report at {h:.0f} ft lies {h / 500:.2f} of the way up, so "
        f"C = [{fmt(c0)}, {fmt(c1)}] (eq. 6–7: the nearer bin weighs more; the paper's 1,700 ft "
        "between 1,500 and 2,000 ft is the same as 200 ft here: [0.6, 0.4]).",
        f"ŷ = {fmt(c0)}·{fmt(first.x_prior[0])} + {fmt(c1)}·{fmt(first.x_prior[1])} = "
        f"{fmt(first.y_hat[0])} m/s (eq. 8), e = {fmt(first.e[0])} m/s (eq. 9), "
        f"S = C P⁻ Cᵀ + R = {fmt(first.S[0, 0], 4)} (eq. 13).",
        f"K = P⁻ Cᵀ / S = [{fmt(k0, 4)}, {fmt(k1, 4)}] (eq. 14): both bins move towards the "
        "report, the nearer one more.",
        f"After the update P[0 ft, 500 ft] = {fmt(p01, 4)} (eq. 16): "
        + ("negative. The report fixed a weighted mean of the two bins, so if one is higher "
           "than estimated the other must be lower." if p01 < 0 else
           "not negative with these numbers."),
        f"**The next second a report lands on the 0 ft bin** (C = [1, 0]): its gain is "
        f"[{fmt(g0, 4)}, {fmt(g1, 4)}]. "
        + (f"The 500 ft bin gets a negative gain through P[0 ft, 500 ft] "
           f"= {fmt(float(second.P_prior[0, 1]), 4)}, and moves by {fmt(g1 * float(second.e[0]))}"
           " m/s, away from the report." if g1 < 0 else
           "The 500 ft bin's gain is not negative with these numbers."),
    ]
    return "\n\n".join(lines)


def _ft(est: WindEstimate, j: int) -> str:
    return f"{est.bins.altitude_ft[j]:,.0f} ft"


def covariance_numbers(snap: WindSnapshot, est: WindEstimate, quantity: str = "speed") -> str:
    """What the heat map shows at this second, and the negative gains it explains."""
    P = np.asarray(snap.P, dtype=float)
    off = P - np.diag(np.diag(P))
    i, j = (int(v) for v in np.unravel_index(int(np.argmin(off)), off.shape))
    lines = [f"P(k∣k) of the {quantity} filter, {P.shape[0]} × {P.shape[0]} bins; diagonal from "
             f"{fmt(float(np.diag(P).min()))} to {fmt(float(np.diag(P).max()))} (m/s)². "
             f"Most negative off-diagonal: P[{_ft(est, i)}, {_ft(est, j)}] = "
             f"{fmt(float(off[i, j]), 4)} (correlation "
             f"{fmt(float(off[i, j] / np.sqrt(P[i, i] * P[j, j])), 2)})."]
    if not len(np.asarray(snap.y)):
        lines.append("No observation this second: only P grows by Q (eq. 12), on its diagonal; "
                     "the off-diagonals stay as the last update left them, and there is no gain "
                     "to show.")
        return "\n\n".join(lines)
    gains = negative_gains(snap)
    if not gains:
        lines.append("This second no bin outside a report's two bins gets a negative gain: "
                     "every such entry of K is zero or positive. Try another second.")
        return "\n\n".join(lines)
    g = gains[0]
    alt = float(snap.alt_ft[g.report])
    lines.append(
        f"The report at {alt:,.0f} ft (between {_ft(est, g.lo)} and {_ft(est, g.lo + 1)}) gives "
        f"the {_ft(est, g.bin)} bin the gain K = {fmt(g.gain, 3)}, though C gives that bin no "
        "weight.")
    m = len(np.asarray(snap.y))
    if m == 1:
        s = float(snap.S[0, 0])
        lines.append(
            f"With one report K = P⁻ Cᵀ / S (eq. 14): the bin's covariance with the predicted "
            f"report, {fmt(float(snap.C[0, g.lo]))}·({fmt(g.p_lo, 4)}) + "
            f"{fmt(float(snap.C[0, g.lo + 1]))}·({fmt(g.p_hi, 4)}) = {fmt(g.pct, 4)}, over "
            f"S = {fmt(s, 4)}. Earlier reports left this bin's errors negatively correlated with "
            "the report's bins (the weighted sum above is negative), so it moves the other way.")
    else:
        lines.append(
            f"This second has {m} reports, so K = P⁻ Cᵀ S⁻¹ (eq. 14) mixes them through S⁻¹: "
            f"the bin's covariance with this report's prediction, (P⁻ Cᵀ) = {fmt(g.pct, 4)}, "
            + ("is negative too: the same sign as the gain." if g.pct < 0 else
               "is not negative: here the negative gain comes from the other reports through "
               "S⁻¹, not from a negative correlation with this one."))
    return "\n\n".join(lines)


__all__ = ["covariance_numbers", "one_bin_numbers", "two_bin_numbers"]
