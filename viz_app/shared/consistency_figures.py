"""Is the noise model believable? The consistency numbers and figures of both filters, shared by
the Wind and Mass tabs' consistency panels (``tabs/wind/consistency_panel.py``,
``tabs/mass/consistency_panel.py``), the Compare tab and the Learn tab's consistency lesson.

Reads what the core computed, nothing is filtered here:

- the Wind tab: the normalised innovation squared NIS/m of every
  second with reports (speed and direction, or east and north), its two-sided 95 % χ² band for
  that second's m reports (divided by m, so seconds with different m share one axis, log
  scale), the running 5-minute mean of NIS/m, and the numbers: the innovation log-likelihood of
  the current settings, NIS/m and the share inside the band over the run and over the last five
  minutes before the current time (``core.wind.consistency``). A "Tune from data" button (the
  session runs the fit) with its progress bar and the likelihood surface of the fit.
- the Mass tab: the running log evidence log p̂(y_1:t | y_0) and the
  share of observation components inside the predictive 95 % interval per step
  (``core.mass.consistency``), and after a run the evidence of n1–n4 side by side.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import plotly.graph_objects as go

from core.mass import MISFIT_INSIDE

WINDOW_S = 300.0  # running window of the NIS numbers
NIS_FLOOR = 1e-3  # NIS/m below this is drawn at it (log axis; 1e-4 read "0" there)
COLOURS = {"speed": "#1f77b4", "direction": "#ff7f0e", "east": "#1f77b4", "north": "#ff7f0e"}
BAND = "rgba(44, 160, 44, 0.18)"
MODEL_COLOURS = {"n1": "#440154", "n2": "#31688e", "n3": "#35b779", "n4": "#b5a300"}


# --- wind -------------------------------------------------------------------------------------


def innovations_of(est: Any) -> dict[str, Any]:
    """``run.innovations()`` of every filter of a ``WindEstimate``; {} when there are none."""
    if est is None:
        return {}
    out = {}
    for name, run in est.runs.items():
        fn = getattr(run, "innovations", None)
        if fn is not None:
            out[name] = fn()
    return out


def nis_series(est: Any) -> dict[str, np.ndarray] | None:
    """Arrays of the NIS plot: minutes, per filter NIS/m and running mean, the band /m."""
    inn = innovations_of(est)
    if not inn:
        return None
    names = list(inn)
    first = inn[names[0]]
    if len(first.k) == 0:
        return None
    out: dict[str, np.ndarray] = {"min": np.asarray(first.k, dtype=float) / 60.0}
    m = np.asarray(first.m, dtype=float)
    out["lower"] = np.maximum(np.asarray(first.lower) / m, NIS_FLOOR)
    out["upper"] = np.asarray(first.upper) / m
    for name in names:
        i = inn[name]
        out[name] = np.maximum(np.asarray(i.nis) / np.asarray(i.m, dtype=float), NIS_FLOOR)
        out[f"{name}_running"] = np.maximum(i.running(WINDOW_S)[0], NIS_FLOOR)
    return out


def window_numbers(inn: Any, k_now: float, window_s: float = WINDOW_S
                   ) -> tuple[float, float, int] | None:
    """Mean NIS/m, share inside the band and seconds, over (k_now − window, k_now]."""
    k = np.asarray(inn.k)
    sel = (k > k_now - window_s) & (k <= k_now)
    if not sel.any():
        return None
    ratio = np.asarray(inn.nis)[sel] / np.asarray(inn.m, dtype=float)[sel]
    return float(ratio.mean()), float(np.mean(inn.inside[sel])), int(sel.sum())


def consistency_markdown(est: Any, t_now: float | None = None) -> str:
    """The running numbers of the Wind tab (module docstring), markdown."""
    inn = innovations_of(est)
    if not inn:
        return "*Consistency: no wind estimate.*"
    total = sum(float(np.sum(i.log_lik)) for i in inn.values())
    rows = ["| filter | NIS/m, run | inside 95 %, run | NIS/m, last 5 min | inside, last 5 min |",
            "|---|---|---|---|---|"]
    for name, i in inn.items():
        s = i.summary()
        recent = None if t_now is None else window_numbers(i, np.floor(t_now - est.t0))
        r = ("–", "–") if recent is None else (f"{recent[0]:.2f}", f"{100 * recent[1]:.0f} %")
        rows.append(f"| {name} | {s.nis_mean:.2f} | {100 * s.nis_inside_95:.0f} % | {r[0]} | "
                    f"{r[1]} |")
    n = len(next(iter(inn.values())).k)
    return (f"**Log-likelihood of these settings: {total:,.1f}** (innovations of {n:,} seconds "
            "with reports, both filters; higher fits the data better).\n\n" + "\n".join(rows)
            + "\n\nConsistent settings give NIS/m ≈ 1 and about 95 % of seconds inside the "
            "band; NIS/m well above 1: R or Q too small (the filter is overconfident); well "
            "below 1: too cautious." + verdict(inn))


def verdict(inn: dict[str, Any]) -> str:
    """One line on what to do when a filter's NIS/m is far from 1 ("" when none is)."""
    far = {name: i.summary().nis_mean for name, i in inn.items()}
    low = [f"{name} {v:.2f}" for name, v in far.items() if v < NIS_LOW]
    high = [f"{name} {v:.2f}" for name, v in far.items() if v > NIS_HIGH]
    if high:
        return (f"\n\n**Overconfident here** (NIS/m {', '.join(high)}): the reports scatter "
                "more than R and Q allow. Raise R_alt or Q, or try *Tune from data*.")
    if low:
        return (f"\n\n**More cautious than the innovations need** (NIS/m {', '.join(low)}): "
                "R or Q could be smaller. *Tune from data* fits them and says whether the fit "
                "also predicts aircraft left out of the profile better; for Mode-S-derived "
                "winds, whose errors last a whole track, it often does not.")
    return ""


NIS_LOW, NIS_HIGH = 0.5, 2.0  # a run's NIS/m outside these gets a verdict line


def surface_figure(x: np.ndarray, y: np.ndarray, loglik: np.ndarray, *, x_label: str,
                   y_label: str, best: tuple[float, float] | None = None,
                   current: tuple[float, float] | None = None,
                   best_label: str = "best") -> go.Figure:
    """The log-likelihood over a grid of two settings (rows: y, columns: x), log-log axes.

    Shown relative to its maximum (0 at the best; −2 is about the edge of a 95 % region for
    two parameters, −3 ≈ χ²₂(0.95)/2), clipped at −50 so the ridge stays visible.
    """
    z = np.asarray(loglik, dtype=float)
    rel = np.clip(z - np.nanmax(z), -50.0, 0.0)
    fig = go.Figure(go.Contour(
        x=np.asarray(x, dtype=float), y=np.asarray(y, dtype=float), z=rel, colorscale="Viridis",
        contours=dict(start=-50.0, end=0.0, size=5.0, showlabels=True),
        colorbar=dict(title="Δ log-lik", thickness=10),
        hovertemplate=f"{x_label} %{{x:.3g}}<br>{y_label} %{{y:.3g}}<br>Δ %{{z:.1f}}"
                      "<extra></extra>"))
    if best is not None:
        fig.add_trace(go.Scatter(x=[best[0]], y=[best[1]], mode="markers", name=best_label,
                                 marker=dict(symbol="star", size=14, color="#d62728")))
    if current is not None:
        fig.add_trace(go.Scatter(x=[current[0]], y=[current[1]], mode="markers",
                                 name="before", marker=dict(symbol="x", size=11,
                                                            color="white")))
    fig.update_xaxes(type="log", title_text=x_label)
    fig.update_yaxes(type="log", title_text=y_label)
    fig.update_layout(title=dict(text="Log-likelihood surface (0 = best)", font=dict(size=12)),
                      margin=dict(l=55, r=10, t=35, b=45), height=330,
                      legend=dict(orientation="h", y=-0.25))
    return fig


# --- mass -------------------------------------------------------------------------------------


def mass_consistency_history(snapshots: list, upto: int) -> dict[str, np.ndarray]:
    """t (s from the first snapshot), running log evidence, per-step and running coverage."""
    snaps = snapshots[: upto + 1]
    if not snaps:
        return {k: np.zeros(0) for k in ("t", "log_evidence", "inside", "inside_running")}
    t0 = float(snapshots[0].t)
    t, inc, seen, inside = [], [], [], []
    for s in snaps:
        c = getattr(s, "consistency", None)
        t.append(float(s.t) - t0)
        inc.append(0.0 if c is None else float(c.log_evidence))
        seen.append(0 if c is None else c.observed)
        inside.append(0 if c is None else c.inside)
    seen_a, inside_a = np.asarray(seen, dtype=float), np.asarray(inside, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(seen_a > 0, inside_a / seen_a, np.nan)
        running = np.cumsum(inside_a) / np.cumsum(seen_a)
    return {"t": np.asarray(t), "log_evidence": np.cumsum(inc), "inside": share,
            "inside_running": np.where(np.cumsum(seen_a) > 0, running, np.nan)}


def evidence_figure(evidence: Mapping[str, Mapping[str, float | None]],
                    running: str | None = None) -> go.Figure:
    """n1–n4 side by side: how far each model's log evidence is below the best (log axis),
    and its predictive coverage against the 95 % it should have."""
    from plotly.subplots import make_subplots

    names = list(evidence)
    raw = [evidence[n]["log_evidence"] for n in names]
    ev = np.array([np.nan if v is None else float(v) for v in raw])
    best = names[int(np.nanargmax(ev))]
    gap = np.nanmax(ev) - ev
    cov = [evidence[n].get("predictive_inside_95") for n in names]
    fig = make_subplots(rows=2, cols=1, vertical_spacing=0.2,
                        subplot_titles=("log evidence below the best, + 1 (log axis)",
                                        "observations inside the predictive 95 % (%); "
                                        "dotted: does not fit below"))
    colours = [MODEL_COLOURS.get(n, "#888888") for n in names]
    labels = [f"{n} ★" if n == best else n for n in names]
    fig.add_trace(go.Bar(
        x=gap + 1.0, y=labels, orientation="h", marker_color=colours,
        text=[f"{e:,.0f}" for e in ev], textposition="auto",
        hovertemplate="%{y}: log evidence %{text}<extra></extra>"), 1, 1)
    fig.add_trace(go.Bar(
        x=[np.nan if c is None else 100.0 * c for c in cov], y=labels, orientation="h",
        marker_color=colours, text=["–" if c is None else f"{100 * c:.0f} %" for c in cov],
        textposition="auto", hovertemplate="%{y}: %{x:.1f} % inside<extra></extra>"), 2, 1)
    fig.add_vline(x=95.0, line=dict(color="#d62728", dash="dash", width=1), row=2, col=1)
    fig.add_vline(x=100.0 * MISFIT_INSIDE, line=dict(color="#ff7f0e", dash="dot", width=1),
                  row=2, col=1)  # under it the model does not fit (core.mass.misfit)
    fig.update_xaxes(type="log", row=1, col=1)
    fig.update_xaxes(range=[0, 100], row=2, col=1)
    fig.update_yaxes(autorange="reversed")
    fig.update_annotations(font_size=11)
    title = f"n1–n4, same seed and data: {best} fits best"
    if running:
        title += f" (this run: {running})"
    fig.update_layout(showlegend=False, height=420, margin=dict(l=45, r=15, t=50, b=25),
                      title=dict(text=title, font=dict(size=12), x=0.5))
    return fig


__all__ = ["consistency_markdown", "evidence_figure", "mass_consistency_history", "nis_series",
           "surface_figure"]
