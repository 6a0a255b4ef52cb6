"""The particle filter's stages, with the numbers of one step read from its snapshot."""

from __future__ import annotations

import time

import numpy as np

from core.mass import FilterParams, MassSnapshot
from viz_app.tabs.learn.lessons.equations import ESS, MASS_EQUATIONS
from viz_app.tabs.learn.lessons.mathml import fmt, math, mi, mn, mo, mtext, row, sub
from viz_app.tabs.learn.lessons.resampling import ridge_shift_kg
from viz_app.tabs.learn.lessons.templates import check_stage, stage_prose

RIDGE = "m–η ridge and thrust model"
# the order core.mass.filter.step runs them: propagate, kernel, weight, resample
MASS_STAGES: list[str] = ["initialise", "propagate", "kernel", "weight", "resample", RIDGE]


_OBS_LABELS = (("x", "m"), ("y", "m"), ("z", "m"), ("v_gx", "m/s"), ("v_gy", "m/s"),
               ("v_z", "m/s"), ("v_wx", "m/s"), ("v_wy", "m/s"))


def mass_lesson(snapshot: MassSnapshot | None, stage: str, params: FilterParams | None = None
                ) -> str:
    """Markdown (with MathML) for one stage of Algorithm 1 at ``snapshot``'s step.

    ``snapshot`` is a :class:`core.mass.filter.MassSnapshot`, ``params`` its ``FilterParams``
    (optional: without it the type limits, Σ_n and kernel σ are not shown).
    """
    check_stage(stage, MASS_STAGES)
    prose = stage_prose("mass.md", stage, MASS_EQUATIONS)
    if snapshot is None:
        return f"### {stage}\n\n{prose}\n\n*Numbers not available: the particle filter has " \
               "not run yet.*"
    ctx = _MassContext(snapshot, params)
    numbers = {"initialise": ctx.initialise, "propagate": ctx.propagate, "weight": ctx.weight,
               "resample": ctx.resample, "kernel": ctx.kernel, RIDGE: ctx.ridge}[stage]()
    return f"### {stage}\n\n{prose}\n\n#### This step\n\n{ctx.header()}\n\n{numbers}"


def _clock(t: float) -> str:
    """Unix seconds as a UTC clock time (other values as seconds)."""
    if t > 1e8:
        return time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(t))
    return f"{fmt(t, 6)} s"


class _MassContext:
    """Formats the numbers of one mass snapshot (reads only)."""

    def __init__(self, snap: MassSnapshot, params: FilterParams | None) -> None:
        self.s, self.p = snap, params
        self.logw = np.asarray(snap.log_weights, dtype=float)
        self.anc = np.asarray(snap.ancestors)
        uniform = self.logw.size > 0 and np.allclose(self.logw, self.logw[0])
        same = np.array_equal(self.anc, np.asarray(snap.display_index))
        self.initial = bool(snap.extra.get("initial", uniform and same))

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
        parts = self.s.particles
        if len(parts):
            m, e = np.asarray(parts.mass_kg), np.asarray(parts.eta)
            out.append(f"Shown particles ({len(parts):,} of {self.s.n:,}): m from "
                       f"{m.min():,.0f} to {m.max():,.0f} kg, η from {e.min():.3f} to "
                       f"{e.max():.3f}.")
        if not self.initial:
            out.append("This step is later than the start: the cloud has already been weighed, "
                       "resampled and moved since.")
        return "\n\n".join(out)

    def _residual_table(self, with_sigma: bool) -> str:
        y = np.asarray(self.s.observed, dtype=float)
        yh = np.asarray(self.s.predicted, dtype=float)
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
        # MathML drops an mtext's edge spaces: no-break spaces keep "71,795 of N = 100,000 (…)"
        shown = f"{ess:,.1f}" if ess < 1000 else f"{ess:,.0f}"
        out.append(math(ESS, mo("="), mn(shown), mtext(f"\u00a0of N = {s.n:,}\u00a0"),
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
        r = self.p.resample_below if self.p is not None else 1.0
        ess, n = float(s.ess), max(s.n, 1)
        if r >= 1.0:
            rule = "Resampling every step (the paper's; resample_below ≥ 1)."
        else:
            rule = (f"Resampling when ESS < r·N = {r:g} × {n:,} = {r * n:,.0f}: ESS = "
                    f"{fmt(ess, 4)}, so this step "
                    + ("resamples." if ess < r * n else "does not: the weights carry over."))
        if not bool(s.extra.get("resampled", True)):
            return f"Scheme: {scheme}. {rule} The cloud after is the cloud before."
        if not self.anc.size:
            return f"*Ancestors not available in this snapshot.* Scheme: {scheme}. {rule}"
        uniq, counts = np.unique(self.anc, return_counts=True)
        return (f"Scheme: {scheme}. {rule} Of the {self.anc.size:,} shown slots, {uniq.size:,} "
                f"distinct ancestors survive; the most copied particle "
                f"(#{int(uniq[counts.argmax()])}) fills {int(counts.max())} slots. With ESS = "
                f"{fmt(ess, 4)} about {100 * ess / n:.1f} % of the cloud carries the estimate.")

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

    def ridge(self) -> str:
        s, p = self.s, self.p
        out = []
        if p is not None:
            perf = p.perf
            out.append(f"{perf.typecode}: thrust of openap's engine {perf.engine}, σ_T = "
                       f"{p.thrust_error:g} (the thrust model's relative error).")
        shift = ridge_shift_kg(s, p.thrust_error if p is not None else 0.1)
        if shift is None:
            out.append("*The ridge through this cloud is not available here (no model in the "
                       "snapshot, or η ± σ_T runs off it).*")
        else:
            sig = p.thrust_error if p is not None else 0.1
            out.append(f"Along the ridge through the cloud's mean (m = {s.mass_mean_kg:,.0f} kg, "
                       f"η = {s.eta_mean:.3f}), η × (1 ± {sig:g}) goes with m from "
                       f"{shift[0]:,.0f} to {shift[1]:,.0f} kg: this climb alone cannot tell "
                       "these apart, so an η (or a thrust model) that far off puts the mass "
                       "there. This is the ridge of this instant; over whole climbs the "
                       "filter's mass moved by 1.3–2.2 times the thrust error.")
        return "\n\n".join(out)
