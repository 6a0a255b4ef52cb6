"""The Learn tab: each stage of both filters with the papers' equations and the step's numbers.

The prose lives in ``wind.md`` and ``mass.md`` (one ``## stage`` section each, ``${eqN}`` for an
equation); the equations are MathML (:mod:`viz_app.lessons.equations`), since viser's markdown
has no LaTeX and Chromium renders MathML inside it. The numbers are read from the snapshots
(``core.wind.kalman.WindSnapshot``, ``core.mass.filter.MassSnapshot``): nothing here filters.
A snapshot that lacks data gives a plain "not available" note instead of a number.
"""

from __future__ import annotations

import functools
import string
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from viz_app.lessons.equations import ESS, MASS_EQUATIONS, WIND_EQUATIONS
from viz_app.lessons.mathml import fmt, frac, math, mi, mn, mo, mtext, paren, row, sub, sup

WIND_STAGES: list[str] = ["power-law start", "building C", "R from d", "P + Q", "S and K",
                          "update"]
MASS_STAGES: list[str] = ["initialise", "propagate", "weight", "resample", "kernel"]
MAX_REPORTS = 4  # reports of one second listed in full; the rest are counted
NO_OBS = "No observation this second: only P grows by Q (eq. 12); x stays as it was."

_HERE = Path(__file__).resolve().parent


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


@functools.cache
def _sections(name: str) -> dict[str, str]:
    """``## stage`` sections of a lesson template (HTML comments dropped)."""
    text = (_HERE / name).read_text(encoding="utf-8")
    out: dict[str, str] = {}
    current: str | None = None
    for line in text.splitlines():
        if line.startswith("## "):
            current = line[3:].strip()
            out[current] = ""
        elif current is not None:
            out[current] += line + "\n"
    return {k: v.strip() for k, v in out.items()}


def _prose(name: str, stage: str, equations: dict[str, str]) -> str:
    return string.Template(_sections(name)[stage]).safe_substitute(equations)


def _check_stage(stage: str, stages: list[str]) -> None:
    if stage not in stages:
        raise ValueError(f"unknown stage {stage!r}; stages: {', '.join(stages)}")


# --- wind -------------------------------------------------------------------------------------

_WIND_UNITS = {"speed": ("m/s", "(m/s)²"), "direction": ("°", "deg²"), "east": ("m/s", "(m/s)²"),
               "north": ("m/s", "(m/s)²")}


def wind_lesson(snapshot: Any, est: Any, stage: str, quantity: str | None = None) -> str:
    """Markdown (with MathML) for one stage of the wind filter at ``snapshot``'s second.

    ``snapshot`` is a :class:`core.wind.kalman.WindSnapshot` of the run ``est.runs[quantity]``
    (default: "speed", or the first run of the components variant); ``est`` a ``WindEstimate``.
    """
    _check_stage(stage, WIND_STAGES)
    prose = _prose("wind.md", stage, WIND_EQUATIONS)
    if snapshot is None or est is None:
        return f"### {stage}\n\n{prose}\n\n*Numbers not available: no wind estimate yet.*"
    if quantity is None:
        quantity = "speed" if "speed" in est.runs else next(iter(est.runs))
    run = est.runs[quantity]
    ctx = _WindContext(snapshot, est, run, quantity)
    numbers = {
        "power-law start": ctx.power_law,
        "building C": ctx.building_c,
        "R from d": ctx.r_from_d,
        "P + Q": ctx.p_plus_q,
        "S and K": ctx.s_and_k,
        "update": ctx.update,
    }[stage]()
    return f"### {stage}\n\n{prose}\n\n#### This step\n\n{ctx.header()}\n\n{numbers}"


class _WindContext:
    """Formats the numbers of one wind snapshot (reads only)."""

    def __init__(self, snap: Any, est: Any, run: Any, quantity: str) -> None:
        self.s, self.est, self.run, self.q = snap, est, run, quantity
        self.alts = np.asarray(est.bins.altitude_ft, dtype=float)
        self.unit, self.var_unit = _WIND_UNITS.get(quantity, ("", ""))
        self.m = len(np.asarray(snap.y))
        self.wrap = bool(getattr(run.params, "wrap", False))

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
        from core.wind.kalman import MIN_REFERENCE_FT, POWER_LAW_P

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
            from viz_app.lessons.mathml import number_matrix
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


# --- mass -------------------------------------------------------------------------------------

_OBS_LABELS = (("x", "m"), ("y", "m"), ("z", "m"), ("v_gx", "m/s"), ("v_gy", "m/s"),
               ("v_z", "m/s"), ("v_wx", "m/s"), ("v_wy", "m/s"))


def mass_lesson(snapshot: Any, stage: str, params: Any = None) -> str:
    """Markdown (with MathML) for one stage of Algorithm 1 at ``snapshot``'s step.

    ``snapshot`` is a :class:`core.mass.filter.MassSnapshot`, ``params`` its ``FilterParams``
    (optional: without it the type limits, Σ_n and kernel σ are not shown).
    """
    _check_stage(stage, MASS_STAGES)
    prose = _prose("mass.md", stage, MASS_EQUATIONS)
    if snapshot is None:
        return f"### {stage}\n\n{prose}\n\n*Numbers not available: the particle filter has " \
               "not run yet.*"
    ctx = _MassContext(snapshot, params)
    numbers = {"initialise": ctx.initialise, "propagate": ctx.propagate, "weight": ctx.weight,
               "resample": ctx.resample, "kernel": ctx.kernel}[stage]()
    return f"### {stage}\n\n{prose}\n\n#### This step\n\n{ctx.header()}\n\n{numbers}"


def _clock(t: float) -> str:
    """Unix seconds as a UTC clock time (other values as seconds)."""
    if t > 1e8:
        return time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(t))
    return f"{fmt(t, 6)} s"


class _MassContext:
    """Formats the numbers of one mass snapshot (reads only)."""

    def __init__(self, snap: Any, params: Any) -> None:
        self.s, self.p = snap, params
        self.logw = np.asarray(getattr(snap, "log_weights", np.zeros(0)), dtype=float)
        anc = getattr(snap, "ancestors", None)
        shown = getattr(snap, "display_index", None)
        self.anc = None if anc is None else np.asarray(anc)
        uniform = self.logw.size > 0 and np.allclose(self.logw, self.logw[0])
        same = (self.anc is not None and shown is not None
                and np.array_equal(self.anc, np.asarray(shown)))
        self.initial = bool(getattr(snap, "extra", {}).get("initial", uniform and same))

    def header(self) -> str:
        s = self.s
        what = "the initial cloud (not yet weighed)" if self.initial else "after weighing"
        return (f"t = {_clock(s.t)}, N = {s.n:,} particles, {what}: "
                f"m = {s.mass_mean_kg:,.0f} ± {s.mass_std_kg:,.0f} kg, "
                f"η = {s.eta_mean:.3f} ± {s.eta_std:.3f} (weighted mean ± σ, eq. 8).")

    def initialise(self) -> str:
        out = []
        if self.p is not None:
            perf = self.p.perf
            out.append(f"{perf.typecode} ({perf.name}): OEW = {perf.oew_kg:,.0f} kg, "
                       f"MTOW = {perf.mtow_kg:,.0f} kg; so η_min runs from 0.8 at OEW to 1 at "
                       "MTOW (eq. 27).")
            out.append(f"Σ_n: noise model {self.p.noise.name}; N = {self.p.particles:,}.")
        else:
            out.append("*Aircraft limits not available (no filter parameters given).*")
        parts = getattr(self.s, "particles", None)
        if parts is not None and len(parts):
            m, e = np.asarray(parts.mass_kg), np.asarray(parts.eta)
            out.append(f"Shown particles ({len(parts):,} of {self.s.n:,}): m from "
                       f"{m.min():,.0f} to {m.max():,.0f} kg, η from {e.min():.3f} to "
                       f"{e.max():.3f}.")
        if not self.initial:
            out.append("This step is later than the start: the cloud has already been weighed, "
                       "resampled and moved since.")
        return "\n\n".join(out)

    def _residual_table(self, with_sigma: bool) -> str:
        y = np.asarray(getattr(self.s, "observed", np.full(8, np.nan)), dtype=float)
        yh = np.asarray(getattr(self.s, "predicted", np.full(8, np.nan)), dtype=float)
        sig = self.p.noise.sigmas if (with_sigma and self.p is not None) else None
        head = "| observable | y_t | E[h(x)] | y − ŷ |" + (" in σ |" if sig is not None else "")
        rule = "|:--|--:|--:|--:|" + ("--:|" if sig is not None else "")
        rows = [head, rule]
        for j, (name, unit) in enumerate(_OBS_LABELS):
            if j >= len(y) or not np.isfinite(y[j]):
                rows.append(f"| {name} | not observed | {yh[j]:.2f} "
                            f"| – |" + (" – |" if sig is not None else ""))
                continue
            r = y[j] - yh[j]
            d = 1 if unit == "m" else 2
            cell = f"| {name} ({unit}) | {y[j]:.{d}f} | {yh[j]:.{d}f} | {r:.{d}f} |"
            if sig is not None:
                cell += f" {fmt(r / sig[j], 2)} |"
            rows.append(cell)
        return "\n".join(rows)

    def propagate(self) -> str:
        out = []
        if self.p is not None:
            ar, perf = self.p.ar, self.p.perf
            out.append(f"AR(1), Table IV or fitted (eq. 30): α_vz = {ar.alpha_vz:.4f}, "
                       f"σ_vz = {ar.sigma_vz:.4f} m/s; α_w = {ar.alpha_wx:.4f}/{ar.alpha_wy:.4f}, "
                       f"σ_w = {ar.sigma_wx:.4f}/{ar.sigma_wy:.4f} m/s. Drag polar: "
                       f"S = {perf.wing_area_m2:g} m², C_d0 = {perf.cd0:g}, k = {perf.k:g}.")
        if self.initial:
            out.append("At the initial step nothing has been propagated yet; the table "
                       "compares the cloud with y_0 it was drawn around.")
        else:
            out.append("The propagated cloud's mean prediction (before weighing) against the "
                       "observation:")
        out.append(self._residual_table(with_sigma=False))
        return "\n\n".join(out)

    def weight(self) -> str:
        s = self.s
        out = []
        if self.initial:
            out.append("The initial cloud is not weighed: it was drawn around y_0, and weighing "
                       "it against y_0 again would count that observation twice. The first "
                       f"weighing is at the next step. ESS = N = {s.n:,}.")
            return "\n\n".join(out)
        if self.p is not None:
            sig = self.p.noise.sigmas
            out.append(f"Noise model {self.p.noise.name}: σ = " + ", ".join(
                f"{n} {fmt(v)} {u}" for (n, u), v in zip(_OBS_LABELS, sig, strict=False)) + ".")
        out.append(self._residual_table(with_sigma=self.p is not None))
        ess = float(s.ess)
        out.append(math(ESS, mo("="), mn(ess, 4), mtext(f" of N = {s.n:,} "),
                        mtext(f"({100 * ess / max(s.n, 1):.1f} %)"), block=True))
        if self.logw.size and np.isfinite(self.logw).any():
            top = float(np.nanmax(self.logw))
            out.append(f"Largest weight among the shown particles: w = {fmt(np.exp(top))} "
                       f"(a uniform weight is 1/N = {fmt(1 / max(s.n, 1))}).")
        return "\n\n".join(out)

    def resample(self) -> str:
        s = self.s
        scheme = self.p.resampling if self.p is not None else "the chosen scheme"
        if self.initial:
            return ("The initial cloud is not resampled: all weights are 1/N. Resampling "
                    f"({scheme}) follows the first weighing.")
        if self.anc is None or not self.anc.size:
            return f"*Ancestors not available in this snapshot.* Scheme: {scheme}."
        uniq, counts = np.unique(self.anc, return_counts=True)
        return (f"Scheme: {scheme}. Of the {self.anc.size:,} shown slots, {uniq.size:,} distinct "
                f"ancestors survive; the most copied particle (#{int(uniq[counts.argmax()])}) "
                f"fills {int(counts.max())} slots. With ESS = {fmt(float(s.ess), 4)} about "
                f"{100 * float(s.ess) / max(s.n, 1):.1f} % of the cloud carries the estimate.")

    def kernel(self) -> str:
        s = self.s
        if self.p is None:
            return "*Kernel σ not available (no filter parameters given).*"
        km, ke, kpsi = self.p.kernel_m, self.p.sigma_kernel_eta, self.p.sigma_kernel_psi_deg
        out = [math(sub(mi("σ"), row(mi("k"), mo(","), mi("m"))), mo("="), mn(km, 4),
                    mtext(" kg, "), sub(mi("σ"), row(mi("k"), mo(","), mi("η"))), mo("="),
                    mn(ke, 3), mtext(", "), sub(mi("σ"), row(mi("k"), mo(","), mi("ψ"))),
                    mo("="), mn(kpsi, 3), mtext("°"), block=True),
               f"The cloud's spread now: σ_m = {s.mass_std_kg:,.0f} kg "
               f"({fmt(s.mass_std_kg / km if km else float('nan'), 3)} × σ_k,m), "
               f"σ_η = {s.eta_std:.4f} ({fmt(s.eta_std / ke if ke else float('nan'), 3)} × σ_k,η)."
               " When the spread is near the kernel's σ, the kernel is what keeps the cloud "
               "alive; after each kernel step m is clipped to [OEW, MTOW] and η to "
               "[η_min(m), 1] (eq. 27)."]
        return "\n\n".join(out)


# --- questions --------------------------------------------------------------------------------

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


__all__ = ["MASS_STAGES", "WIND_STAGES", "Question", "mass_lesson", "mass_questions",
           "wind_lesson", "wind_questions"]
