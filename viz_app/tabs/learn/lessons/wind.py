"""The wind filter's stages, with the numbers of one second read from its snapshot."""

from __future__ import annotations

import numpy as np

from core.wind import MIN_REFERENCE_FT, POWER_LAW_P, WindEstimate, WindFilterRun, WindSnapshot
from viz_app.tabs.learn.lessons.equations import WIND_EQUATIONS
from viz_app.tabs.learn.lessons.first_steps import LessonNumbers
from viz_app.tabs.learn.lessons.first_text import (
    covariance_numbers,
    one_bin_numbers,
    two_bin_numbers,
)
from viz_app.tabs.learn.lessons.mathml import (
    fmt,
    frac,
    math,
    mi,
    mn,
    mo,
    mtext,
    number_matrix,
    paren,
    row,
    sub,
    sup,
)
from viz_app.tabs.learn.lessons.templates import check_stage, stage_prose

ONE_BIN, TWO_BINS, COVARIANCE = "one bin (scalar Kalman filter)", "two bins and C", \
    "P and its off-diagonals"
# the order a learner meets them: one bin, two bins, then the full profile's steps
WIND_STAGES: list[str] = [ONE_BIN, TWO_BINS, "power-law start", "building C", "R from d",
                          "P + Q", "S and K", "update", COVARIANCE]
MAX_REPORTS = 4  # reports of one second listed in full; the rest are counted
NO_OBS = "No observation this second: only P grows by Q (eq. 12); x stays as it was."


_WIND_UNITS = {"speed": ("m/s", "(m/s)²"), "direction": ("°", "deg²"), "east": ("m/s", "(m/s)²"),
               "north": ("m/s", "(m/s)²")}


def wind_lesson(snapshot: WindSnapshot | None, est: WindEstimate | None, stage: str,
                quantity: str | None = None, numbers: LessonNumbers | None = None) -> str:
    """Markdown (with MathML) for one stage of the wind filter at ``snapshot``'s second.

    ``snapshot`` is a :class:`core.wind.snapshot.WindSnapshot` of the run ``est.runs[quantity]``
    (default: "speed", or the first run of the components variant); ``est`` a ``WindEstimate``.
    The one- and two-bin stages use ``numbers`` (the learner's own, default
    :class:`LessonNumbers`), not the flight.
    """
    check_stage(stage, WIND_STAGES)
    prose = stage_prose("wind.md", stage, WIND_EQUATIONS)
    if stage in (ONE_BIN, TWO_BINS):
        n = numbers or LessonNumbers()
        body = one_bin_numbers(n) if stage == ONE_BIN else two_bin_numbers(n)
        return f"### {stage}\n\n{prose}\n\n#### Your numbers\n\n{body}"
    if snapshot is None or est is None:
        return f"### {stage}\n\n{prose}\n\n*Numbers not available: no wind estimate yet.*"
    if quantity is None:
        quantity = "speed" if "speed" in est.runs else next(iter(est.runs))
    run = est.runs[quantity]
    ctx = _WindContext(snapshot, est, run, quantity)
    text = {
        "power-law start": ctx.power_law,
        "building C": ctx.building_c,
        "R from d": ctx.r_from_d,
        "P + Q": ctx.p_plus_q,
        "S and K": ctx.s_and_k,
        "update": ctx.update,
        COVARIANCE: lambda: covariance_numbers(snapshot, est, quantity),
    }[stage]()
    return f"### {stage}\n\n{prose}\n\n#### This step\n\n{ctx.header()}\n\n{text}"


class _WindContext:
    """Formats the numbers of one wind snapshot (reads only)."""

    def __init__(self, snap: WindSnapshot, est: WindEstimate, run: WindFilterRun,
                 quantity: str) -> None:
        self.s, self.est, self.run, self.q = snap, est, run, quantity
        self.alts = np.asarray(est.bins.altitude_ft, dtype=float)
        self.unit, self.var_unit = _WIND_UNITS.get(quantity, ("", ""))
        self.m = len(np.asarray(snap.y))
        self.wrap = bool(run.params.wrap)

    # helpers
    def val(self, v: float) -> str:
        v = float(v) % 360.0 if self.wrap else float(v)
        return f"{fmt(v)} {self.unit}".strip()

    def ft(self, j: int) -> str:
        return f"{self.alts[j]:.0f}"

    def header(self) -> str:
        n = self.m
        obs = f"{n} observation{'s' if n != 1 else ''}" if n else "no observation"
        return (f"Second k = {self.s.k} ({fmt(self.s.t - self.est.t0, 6)} s after the first "
                f"report), {self.q} filter: {obs} this second.")

    def pair(self, j: int) -> tuple[int, float, float]:
        """Lower bin and the two weights of C's row j (eq. 6-7), read from the snapshot."""
        c = np.asarray(self.s.C[j], dtype=float)
        nz = np.flatnonzero(c)
        lo = int(nz[0]) if nz.size else 0
        if lo == len(self.alts) - 1:  # a report at the top bin: weights [0, 1]
            lo -= 1
        return lo, float(c[lo]), float(c[lo + 1])

    def reports(self) -> tuple[range, str]:
        shown = range(min(self.m, MAX_REPORTS))
        more = self.m - len(shown)
        tail = f"\n\n…and {more} more report{'s' if more != 1 else ''} this second." if more else ""
        return shown, tail

    # stages
    def power_law(self) -> str:
        st, obs = self.est.settings, self.est.observations
        if st.nominal is not None:
            v0, h0, d0 = st.nominal
            src = "the nominal wind given"
        elif len(obs):
            v0, h0, d0 = float(obs.speed_ms[0]), float(obs.alt_ft[0]), float(obs.direction_deg[0])
            src = "the first observation"
        else:
            return "*Not available: no observation to start from.*"
        h0_used = max(h0, MIN_REFERENCE_FT)
        lines = [f"Reference point from {src}: h₀ = {h0_used:.0f} ft"
                 + (f" (reported {h0:.0f} ft, raised to {MIN_REFERENCE_FT:.0f} ft)"
                    if h0_used != h0 else "")
                 + f", V₀ = {fmt(v0)} m/s, from {fmt(d0)}°; p = 1/{round(1 / POWER_LAW_P)}."]
        if self.q == "direction":
            lines.append("The direction filter starts with the same direction in every bin "
                         "(the paper gives no direction profile).")
        p7 = round(1 / POWER_LAW_P)
        lines.append(math(mi("V"), mo("="), mn(v0), mo("·"),
                          sup(paren(frac(mi("h"), mtext(f"{h0_used:.0f} ft"))),
                              row(mn(1), mo("/"), mn(p7))), block=True))
        x0 = np.asarray(self.run.x0, dtype=float)
        step = max(1, len(self.alts) // 5)
        rows = ["| altitude (ft) | x₀ (initial) | x(k∣k−1) now |", "|---:|---:|---:|"]
        for j in list(range(0, len(self.alts), step))[:6]:
            rows.append(f"| {self.ft(j)} | {self.val(x0[j])} | {self.val(self.s.x_prior[j])} |")
        lines.append("\n".join(rows))
        lines.append(f"Initial P = p₀·I with p₀ = {fmt(self.run.params.p0)} {self.var_unit}.")
        return "\n\n".join(lines)

    def building_c(self) -> str:
        if not self.m:
            return NO_OBS + " C is empty (0 rows)."
        shown, tail = self.reports()
        out = []
        for j in shown:
            lo, c0, c1 = self.pair(j)
            xa, xb = self.s.x_prior[lo], self.s.x_prior[lo + 1]
            out.append(
                f"- observation at {self.s.alt_ft[j]:.0f} ft: C = [{fmt(c0)}, {fmt(c1)}] on "
                f"{self.ft(lo)}/{self.ft(lo + 1)} ft; ŷ = {fmt(c0)}·{self.val(xa)} + "
                f"{fmt(c1)}·{self.val(xb)} = {self.val(self.s.y_hat[j])}, "
                f"y = {self.val(self.s.y[j])}, e = y − ŷ = {fmt(self.s.e[j])} {self.unit}")
            if j == 0:
                out.append("\n  " + math(
                    sub(mi("C"), mn(1)), mo("="),
                    row(mo("["), mo("…"), mo(","), mn(c0), mo(","), mn(c1), mo(","), mo("…"),
                        mo("]")),
                    mspace_text(f"columns {self.ft(lo)} and {self.ft(lo + 1)} ft")) + "\n")
        if self.wrap:
            out.append("- e is wrapped to [−180°, 180°) (eq. 9): 350° and 10° are 20° apart.")
        return "\n".join(out) + tail

    def r_from_d(self) -> str:
        if not self.m:
            return NO_OBS + " R is empty."
        p = self.run.params
        shown, tail = self.reports()
        out = [f"R_alt = {fmt(p.r_alt)} {self.var_unit}, α = {fmt(p.alpha)} {self.var_unit} "
               f"per NM ({self.est.own.label})."]
        for j in shown:
            d, r = float(self.s.d_nm[j]), float(self.s.R[j])
            out.append(f"- observation at {self.s.alt_ft[j]:.0f} ft: d = {fmt(d, 3)} NM, "
                       f"R = {fmt(p.r_alt)} + {fmt(p.alpha)}·{fmt(d, 3)} = {fmt(r, 4)} "
                       f"{self.var_unit} (σ = {fmt(np.sqrt(r))} {self.unit})")
        j = 0
        out.append("\n" + math(sub(mi("R"), row(mn(1), mo(","), mn(1))), mo("="), mn(p.r_alt),
                               mo("+"), mn(p.alpha), mo("·"), mn(float(self.s.d_nm[j]), 3), mo("="),
                               mn(float(self.s.R[j]), 4), block=True))
        return "\n".join(out) + tail

    def p_plus_q(self) -> str:
        q = self.run.params.q
        lines = [f"Q = q·I with q = {fmt(q)} {self.var_unit} per second."]
        if self.m:
            bins = sorted({b for j in self.reports()[0] for b in (self.pair(j)[0],
                                                                    self.pair(j)[0] + 1)})
        else:
            lines.insert(0, "No observation this second: only P grows by Q.")
            bins = list(range(0, len(self.alts), max(1, len(self.alts) // 5)))[:6]
        rows = ["| altitude (ft) | P(k∣k−1) | ±2σ |", "|---:|---:|---:|"]
        for b in bins:
            pv = float(self.s.P_prior[b, b])
            rows.append(f"| {self.ft(b)} | {fmt(pv)} {self.var_unit} | "
                        f"±{fmt(2 * np.sqrt(pv))} {self.unit} |")
        lines.append("\n".join(rows))
        if self.m:
            lines.append("Every second since the last update added Q to these diagonals.")
        return "\n\n".join(lines)

    def s_and_k(self) -> str:
        if not self.m:
            return NO_OBS + " S and K are empty: nothing to weigh."
        S, K = np.asarray(self.s.S, dtype=float), np.asarray(self.s.K, dtype=float)
        out = []
        if self.m <= MAX_REPORTS:
            out.append(math(mi("S"), mo("="), number_matrix(S), mtext(f" {self.var_unit}"),
                            block=True))
        else:
            out.append("diag S = " + ", ".join(fmt(v) for v in np.diag(S)[:MAX_REPORTS])
                       + f", … {self.var_unit}")
        shown, tail = self.reports()
        for j in shown:
            col = K[:, j]
            top = [b for b in np.argsort(-np.abs(col))[:3]
                   if abs(col[b]) > 1e-3 * np.abs(col).max()]
            gains = ", ".join(f"{self.ft(b)} ft: {fmt(col[b])}" for b in sorted(top))
            out.append(f"- gain for the observation at {self.s.alt_ft[j]:.0f} ft (column {j + 1} "
                       f"of K): {gains}")
        return "\n".join(out) + tail

    def update(self) -> str:
        if not self.m:
            return NO_OBS
        out = []
        shown, tail = self.reports()
        for j in shown:
            out.append(f"- observation at {self.s.alt_ft[j]:.0f} ft: y = {self.val(self.s.y[j])}"
                       f", ŷ = {self.val(self.s.y_hat[j])}, e = {fmt(self.s.e[j])} {self.unit}")
        dx = np.asarray(self.s.x, dtype=float) - np.asarray(self.s.x_prior, dtype=float)
        top = sorted(np.argsort(-np.abs(dx))[:4])
        rows = ["| altitude (ft) | x(k∣k−1) | K e | x(k∣k) | P before → after |",
                "|---:|---:|---:|---:|---:|"]
        for b in top:
            rows.append(f"| {self.ft(b)} | {self.val(self.s.x_prior[b])} | {fmt(dx[b])} | "
                        f"{self.val(self.s.x[b])} | {fmt(self.s.P_prior[b, b])} → "
                        f"{fmt(self.s.P[b, b])} |")
        return "\n".join(out) + tail + "\n\n" + "\n".join(rows)


def mspace_text(text: str) -> str:
    """A gap and a text note inside a formula."""
    return '<mspace width="1em"/>' + mtext(text)
