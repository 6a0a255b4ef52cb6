"""The mass panel: the particle filter of Sun et al. as the learner watches it.

Widgets (built in the current GUI folder/tab):

- the particle cloud in (m, η) space, coloured by normalised weight (plotly). The snapshot
  holds a display subsample of the N particles (``core.mass.filter``: every k-th particle);
  the scatter draws at most :data:`CLOUD_CAP` of those (a fixed stride, so the same particles
  stay on screen from step to step); above the cap a weighted density of all shown particles
  (``DENSITY_BINS``² histogram) lies under them. The truth is a cross; the answer, a diamond.
- m and η against time (uPlot), as the paper's Fig. 2 and 4: the weighted mean, a ±2σ band and
  the min–max envelope (of the shown particles: the snapshot keeps no min/max of all N), and
  the truth when known.
- the effective sample size 1/Σw² against time, with N, and on the right axis Σ 1/ESS so far
  with its threshold (``core.mass.collapse``: above it the particles are too few for the
  segment).
- a progress bar while the filter runs.

The time plots' x axis is fixed to the climb segment's span once a run knows it
(:meth:`MassPanel.set_span`), never auto-ranged (see :mod:`viz_app.tabs.wind.panel`); their y axes
are wide enough for "100,000". The cloud's axes are fixed to OEW–MTOW and the η range of eq. 27
(:meth:`MassPanel.set_limits`) so a cloud collapsing under n1 shows as a collapse, unless the
user ticks "Autoscale the cloud".

Optionally the shown particles' positions are drawn in the 3-D scene as a point cloud
(``SCENE_NAME``), coloured like the cloud plot, scaled by ``scene_units_per_m`` (the scene's
frame is the flight's local ENU frame; set it to whatever the scene uses). Reads snapshots only.
"""

from __future__ import annotations

import threading

import numpy as np
import plotly.graph_objects as go
import viser
import viser.uplot as uplot

from core.mass import COLLAPSE_ESS, DEPLETION, MassSnapshot, SegmentPosterior, depletion
from viz_app.shared.uplots import add_uplot
from viz_app.tabs.mass.answer_mark import answer_trace
from viz_app.tabs.mass.time_plots import (
    add_ess_plot,
    depletion_top,
    ess_scales,
    segment_scale,
    time_axes,
)

CLOUD_CAP = 2000  # particles drawn in the (m, η) scatter at most
SCENE_CAP = 10_000  # particles drawn in the 3-D scene at most (~0.2 s in a software browser)
DENSITY_BINS = 40
SCENE_NAME = "/mass/particles"
BAND = "rgba(31, 119, 180, 0.25)"
ENVELOPE = "rgba(128, 128, 128, 0.18)"
POSTERIOR = "#d62fa0"  # the segment posterior (magenta)
POSTERIOR_BAND = "rgba(214, 47, 160, 0.3)"  # its ±2σ along the ridge
ETA_RANGE = (0.8, 1.0)  # η_min(m) of eq. 27 spans [0.8, 1]
SUBTITLE_CHARS = 64  # a line of the cloud's subtitle: the panel's width at 1366 × 768


def stride_subsample(n: int, cap: int) -> np.ndarray:
    """Indices of at most ``cap`` of ``n`` items, every k-th with k = ⌈n / cap⌉."""
    k = max(1, -(-n // max(1, cap)))
    return np.arange(0, n, k)


def relative_weights(log_w: np.ndarray) -> np.ndarray:
    """exp(log w − max log w): 1 for the heaviest shown particle, 0 for impossible ones."""
    lw = np.asarray(log_w, dtype=float)
    if not lw.size or not np.isfinite(lw).any():
        return np.ones(lw.size)
    return np.exp(lw - np.nanmax(lw[np.isfinite(lw)]))


def viridis(v: np.ndarray) -> np.ndarray:
    """Scene point colours, a viridis approximation: (n, 3) uint8 from v in [0, 1]."""
    stops = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]],
                     dtype=float)
    x = np.clip(np.nan_to_num(np.asarray(v, dtype=float)), 0.0, 1.0) * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[:, None]
    return (stops[i] * (1 - f) + stops[i + 1] * f).astype(np.uint8)


def history(snapshots: list[MassSnapshot], upto: int) -> dict[str, np.ndarray]:
    """Per-step summaries of ``snapshots[: upto + 1]`` (t from the first snapshot, s)."""
    snaps = snapshots[: upto + 1]
    t0 = float(snapshots[0].t)
    out: dict[str, list[float]] = {k: [] for k in (
        "t", "m", "m_std", "m_min", "m_max", "eta", "eta_std", "eta_min", "eta_max", "ess", "n")}
    for s in snaps:
        out["t"].append(float(s.t) - t0)
        out["m"].append(float(s.mass_mean_kg))
        out["m_std"].append(float(s.mass_std_kg))
        out["eta"].append(float(s.eta_mean))
        out["eta_std"].append(float(s.eta_std))
        out["ess"].append(float(s.ess))
        out["n"].append(float(s.n))
        p = s.particles
        if len(p):
            m, e = np.asarray(p.mass_kg), np.asarray(p.eta)
            out["m_min"].append(float(m.min()))
            out["m_max"].append(float(m.max()))
            out["eta_min"].append(float(e.min()))
            out["eta_max"].append(float(e.max()))
        else:  # no particles shown: the envelope collapses to the mean
            for key, mean in (("m", s.mass_mean_kg), ("eta", s.eta_mean)):
                out[f"{key}_min"].append(float(mean))
                out[f"{key}_max"].append(float(mean))
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


class MassPanel:
    """Plots of the particle filter; :meth:`show` redraws for one step (thread-safe)."""

    def __init__(self, gui: viser.GuiApi, scene: viser.SceneApi | None, *,
                 scene_units_per_m: float | None = None) -> None:
        self.gui, self.scene = gui, scene
        self.scene_units_per_m = scene_units_per_m  # None: no particle cloud in the 3-D scene
        self._lock = threading.Lock()
        self._cache: tuple[int, int, dict[str, np.ndarray]] | None = None
        self.span_s = 60.0  # the time plots' x range until a run knows its segment
        self.limits: tuple[float, float] | None = None  # OEW, MTOW of the run (kg)
        self._last: tuple[list[MassSnapshot], int, dict[str, float | None] | None] | None = None
        self.status = gui.add_markdown("*Mass filter: not run yet.*")
        self.progress_bar = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.cloud_plot = gui.add_plotly(self._empty_cloud(), aspect=1.1,
                                         config={"displayModeBar": False})
        self.autoscale = gui.add_checkbox(
            "Autoscale the cloud", False,
            hint="Off: m on OEW–MTOW and η on [0.8, 1] (eq. 27), so a collapse shows")
        self.autoscale.on_update(lambda _: self.redraw())
        self.show_posterior = gui.add_checkbox(
            "Segment posterior (no kernel)", False,
            hint="Where the whole segment and the prior put (m, η) with m and η held fixed, "
                 "without the kernel that lets the cloud forget the segment's start: the "
                 "segment's ridge, its ±2σ (thick) and the mean, in magenta (under half "
                 "a second to compute)")
        self.posterior: SegmentPosterior | None = None  # drawn while show_posterior is ticked
        self.posterior_note = ""  # shown in the cloud's subtitle while ticked
        self.answer: tuple[SegmentPosterior, str] | None = None  # a posterior that answers
        self.mass_plot = self._series_plot("Mass m (kg)", "kg")
        self.eta_plot = self._series_plot("Thrust setting η", "")
        self.d_top = depletion_top(0.0)  # the ESS plot's right axis: Σ 1/ESS up to this
        self.ess_plot = add_ess_plot(gui, self.span_s)
        self.scene_cloud: viser.PointCloudHandle | None = None

    # --- widgets ------------------------------------------------------------------------------

    def _series_plot(self, title: str, unit: str) -> viser.GuiUplotHandle:
        """Mean, ±2σ band, min–max envelope and truth of one quantity (7 series)."""
        z = np.zeros(1)
        return add_uplot(self.gui, data=(z,) * 7,
            series=self._series(unit, truth=False),
            bands=(uplot.Band(series=(3, 2), fill=BAND), uplot.Band(series=(5, 4), fill=ENVELOPE)),
            title=title, scales=segment_scale(self.span_s), axes=time_axes(), aspect=2.0)

    @staticmethod
    def _series(unit: str, truth: bool) -> tuple[uplot.Series, ...]:
        u = f" ({unit})" if unit else ""
        return (uplot.Series(label="t (s)"),
                uplot.Series(label="mean" + u, stroke="#1f77b4", width=2),
                uplot.Series(label="−2σ", stroke="rgba(31,119,180,0.5)", width=1),
                uplot.Series(label="+2σ", stroke="rgba(31,119,180,0.5)", width=1),
                uplot.Series(label="min", stroke="rgba(120,120,120,0.6)", width=1),
                uplot.Series(label="max", stroke="rgba(120,120,120,0.6)", width=1),
                uplot.Series(label="truth", stroke="#2ca02c", width=2, dash=(6.0, 3.0),
                             show=truth))

    @staticmethod
    def _empty_cloud() -> go.Figure:
        fig = go.Figure()
        fig.update_layout(title=dict(text="Particles (m, η)", font=dict(size=13), x=0.5,
                                     xanchor="center"),
                          margin=dict(l=55, r=10, t=60, b=45),
                          xaxis_title="m (kg)", yaxis_title="η", showlegend=False)
        return fig

    def set_span(self, span_s: float) -> None:
        """Fix the time plots' x range to a run's segment (s); nothing when unchanged."""
        with self._lock:
            if float(span_s) == self.span_s:
                return
            self.span_s = float(span_s)
            for plot in (self.mass_plot, self.eta_plot):
                plot.scales = segment_scale(self.span_s)
            self.ess_plot.scales = ess_scales(self.span_s, self.d_top)

    def set_limits(self, oew_kg: float, mtow_kg: float) -> None:
        """The cloud's fixed mass axis (the run's aircraft)."""
        self.limits = (float(oew_kg), float(mtow_kg))

    def set_posterior(self, post: SegmentPosterior | None, note: str = "",
                      answer: tuple[SegmentPosterior, str] | None = None) -> None:
        """The segment posterior drawn while ticked (None: ``note`` says why); the answer's."""
        self.posterior, self.posterior_note, self.answer = post, note, answer

    def redraw(self) -> None:
        """The last step shown, again (the autoscale and posterior toggles)."""
        last = self._last
        if last is not None:
            self.show(*last)

    # --- public -------------------------------------------------------------------------------

    def progress(self, done: int, total: int) -> None:
        """Show how far the filter has run; hidden again when done == total."""
        with self._lock:
            frac = 0.0 if total <= 0 else min(1.0, max(0.0, done / total))
            running = total > 0 and done < total
            self.progress_bar.value = 100.0 * frac
            self.progress_bar.visible = running
            self.status.content = (f"*Particle filter running: step {done} of {total}…*"
                                   if running else f"*Particle filter: {total} steps done.*")

    def show(self, snapshots: list[MassSnapshot], upto: int,
             truth: dict[str, float | None] | None) -> None:
        """Redraw every plot for step ``upto`` (clipped to the snapshots there are)."""
        with self._lock:
            if not snapshots:
                self.status.content = "*Mass filter: not available (no snapshots: the file has " \
                                      "no usable climb, or the filter has not run).*"
                return
            self._last = (snapshots, upto, truth)
            upto = int(np.clip(upto, 0, len(snapshots) - 1))
            truth = truth or {}
            snap = snapshots[upto]
            self.cloud_plot.figure = self._cloud_figure(snap, truth)  # first: the one watched
            h = self._history(snapshots, upto)
            self._draw_series(self.mass_plot, h, "m", truth.get("mass_kg"), "kg")
            self._draw_series(self.eta_plot, h, "eta", truth.get("eta"), "")
            d = depletion(h["ess"])
            if (top := depletion_top(d[-1])) != self.d_top:  # the run outgrew the right axis
                self.d_top = top
                self.ess_plot.scales = ess_scales(self.span_s, top)
            self.ess_plot.data = (h["t"], h["ess"], h["n"], d, np.full(h["t"].size, DEPLETION))
            self._draw_scene(snap)
            self.status.content = (
                f"Step {upto} of {len(snapshots) - 1}, t = {h['t'][-1]:.0f} s: "
                f"m = {snap.mass_mean_kg:,.0f} ± {snap.mass_std_kg:,.0f} kg, "
                f"η = {snap.eta_mean:.3f} ± {snap.eta_std:.3f}, ESS {snap.ess:,.0f} of "
                f"{snap.n:,}")

    # --- drawing ------------------------------------------------------------------------------

    def _history(self, snapshots: list[MassSnapshot], upto: int) -> dict[str, np.ndarray]:
        """Summaries of all snapshots, computed once per list and sliced per step."""
        key = (id(snapshots), len(snapshots))
        if self._cache is None or self._cache[:2] != key:
            self._cache = (*key, history(snapshots, len(snapshots) - 1))
        return {k: v[: upto + 1] for k, v in self._cache[2].items()}

    def _draw_series(self, plot: viser.GuiUplotHandle, h: dict[str, np.ndarray], key: str,
                     truth: float | None, unit: str) -> None:
        mean, std = h[key], h[f"{key}_std"]
        known = truth is not None and bool(np.isfinite(truth))
        line = np.full_like(mean, truth) if truth is not None and known else mean.copy()
        plot.data = (h["t"], mean, mean - 2 * std, mean + 2 * std, h[f"{key}_min"],
                     h[f"{key}_max"], line)
        if plot.series[6].get("show") != known:
            plot.series = self._series(unit, truth=known)

    def _cloud_figure(self, snap: MassSnapshot, truth: dict[str, float | None]) -> go.Figure:
        fig = self._empty_cloud()
        p = snap.particles
        if not len(p):
            fig.add_annotation(text="no particles in this snapshot", showarrow=False)
            return fig
        m, e = np.asarray(p.mass_kg, dtype=float), np.asarray(p.eta, dtype=float)
        w = relative_weights(snap.log_weights)
        if len(m) > CLOUD_CAP:
            hist, xe, ye = np.histogram2d(m, e, bins=DENSITY_BINS, weights=w)
            fig.add_trace(go.Heatmap(z=hist.T, x=0.5 * (xe[1:] + xe[:-1]),
                                     y=0.5 * (ye[1:] + ye[:-1]), colorscale="Greys",
                                     showscale=False, opacity=0.6, hoverinfo="skip"))
        keep = stride_subsample(len(m), CLOUD_CAP)
        fig.add_trace(go.Scattergl(  # WebGL: 2,000 SVG markers took 0.4–0.9 s to redraw
            x=m[keep], y=e[keep], mode="markers",
            marker=dict(size=4, color=w[keep], colorscale="Viridis", cmin=0.0, cmax=1.0,
                        colorbar=dict(title="w / max w", thickness=10)),
            hovertemplate="m %{x:.0f} kg<br>η %{y:.3f}<extra></extra>"))
        ridge = _ridge(snap, w)
        if ridge is not None:
            fig.add_trace(go.Scatter(
                x=ridge[0], y=ridge[1], mode="lines", line=dict(color="#ff7f0e", dash="dash"),
                name="m–η ridge", hovertemplate="ridge: m %{x:.0f} kg, η %{y:.3f}"
                                                "<extra>same acceleration</extra>"))
        note = ""
        if self.show_posterior.value:
            note = self._add_posterior(fig)
        mt, et = truth.get("mass_kg"), truth.get("eta")
        if mt is not None and et is not None:
            fig.add_trace(go.Scatter(x=[mt], y=[et], mode="markers", name="truth",
                                     marker=dict(symbol="x", size=12, color="#d62728"),
                                     hovertemplate="truth<extra></extra>"))
        if self.answer is not None:
            fig.add_trace(answer_trace(*self.answer))
        # the collapse state: the ESS and how many ancestors the shown particles descend from
        anc = int(np.unique(np.asarray(snap.ancestors)).size)
        state = f"ESS {snap.ess:,.0f}, {anc:,} ancestors" + (
            ": collapsed" if snap.ess < COLLAPSE_ESS else "")
        if self.limits is not None and not self.autoscale.value:
            lo, hi = self.limits
            pad = 0.02 * (hi - lo)
            fig.update_xaxes(range=[lo - pad, hi + pad])
            fig.update_yaxes(range=[ETA_RANGE[0] - 0.005, ETA_RANGE[1] + 0.005])
            out = _clamp_outside(m[keep], e[keep], (lo, hi), ETA_RANGE)
            if out is not None:
                fig.add_trace(out[0])
                state += f"; {out[1]:,} outside the axes, drawn at the edge (▲)"
        dense = "; grey: the density of all" if len(m) > CLOUD_CAP else ""
        words = f"{len(keep):,} of {snap.n:,} shown, {state}; colour: weight{dense}{note}"
        lines = clause_lines(words, SUBTITLE_CHARS)  # a title does not wrap by itself
        fig.update_layout(title_text="Particles (m, η)<br>" + "<br>".join(
            f"<sup>{line}</sup>" for line in lines), margin=dict(t=44 + 17 * len(lines)))
        return fig

    def _add_posterior(self, fig: go.Figure) -> str:
        """The segment posterior's ridge, ±2σ and mean (magenta); the subtitle's words for it."""
        post = self.posterior
        if post is None:
            return f"; {self.posterior_note or 'segment posterior: waits for the run to end'}"
        rm, re_ = post.ridge()
        fig.add_trace(go.Scatter(
            x=rm, y=re_, mode="lines", line=dict(color=POSTERIOR, width=1.5),
            name="segment's ridge", hovertemplate="whole segment's ridge: m %{x:.0f} kg, "
                                                  "η %{y:.3f}<extra></extra>"))
        two = np.abs(rm - post.mass_kg) <= 2 * post.mass_std_kg  # ±2σ along the ridge
        fig.add_trace(go.Scatter(
            x=rm[two], y=re_[two], mode="lines", line=dict(color=POSTERIOR_BAND, width=8),
            name="segment posterior ±2σ", hoverinfo="skip"))
        fig.add_trace(go.Scatter(
            x=[post.mass_kg], y=[post.eta_mean], mode="markers",
            marker=dict(symbol="diamond", size=11, color=POSTERIOR,
                        line=dict(color="white", width=1)),
            name="segment posterior", hovertemplate="segment posterior (no kernel): m "
            "%{x:.0f} kg, η %{y:.3f}<extra></extra>"))
        return (f"; magenta: segment posterior {post.mass_kg:,.0f} ± "
                f"{2 * post.mass_std_kg:,.0f} kg (2σ)")

    def _draw_scene(self, snap: MassSnapshot) -> None:
        if self.scene_units_per_m is None or self.scene is None:
            return
        p = snap.particles
        keep = stride_subsample(len(p), SCENE_CAP)
        pts = np.stack([np.asarray(p.x_m)[keep], np.asarray(p.y_m)[keep],
                        np.asarray(p.z_m)[keep]], axis=1).astype(np.float32)
        pts *= np.float32(self.scene_units_per_m)
        colours = viridis(relative_weights(snap.log_weights)[keep])
        self.scene_cloud = self.scene.add_point_cloud(
            SCENE_NAME, points=pts, colors=colours, point_size=0.02, precision="float32")


def _ridge(snap: MassSnapshot, w: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The m–η ridge through the shown cloud's mean (every point climbs alike), clipped to
    the cloud's η range widened by half; None without the model in the snapshot."""
    extra = getattr(snap, "extra", None) or {}
    if "perf" not in extra or not len(snap.particles) or not np.isfinite(w).all() \
            or w.sum() <= 0:
        return None
    from core.mass import ridge_of_cloud

    m, eta = ridge_of_cloud(snap.particles, w, extra["perf"], extra["conditions"])
    e = np.asarray(snap.particles.eta, dtype=float)
    lo, hi = float(e.min()), float(e.max())
    pad = 0.5 * max(hi - lo, 0.02)
    keep = (eta >= lo - pad) & (eta <= hi + pad)
    return (m[keep], eta[keep]) if keep.sum() >= 2 else None


__all__ = ["CLOUD_CAP", "SCENE_CAP", "MassPanel", "history", "relative_weights",
           "stride_subsample"]


def clause_lines(text: str, width: int) -> list[str]:
    """``text``'s clauses (split at "; ") packed into lines of at most ``width`` characters
    (a longer clause keeps a line of its own): a line breaks between clauses, never inside
    one, so "19,990 ancestors" or ": collapsed" stay whole."""
    lines: list[str] = []
    for clause in text.split("; "):
        if lines and len(lines[-1]) + 2 + len(clause) <= width:
            lines[-1] += "; " + clause
        else:
            lines.append(clause)
    return lines


def _clamp_outside(m: np.ndarray, eta: np.ndarray, m_range: tuple[float, float],
                   eta_range: tuple[float, float]) -> tuple[go.Scatter, int] | None:
    """Markers at the edge of the fixed axes for the particles outside them, and their count."""
    out = (m < m_range[0]) | (m > m_range[1]) | (eta < eta_range[0]) | (eta > eta_range[1])
    if not out.any():
        return None
    cm = np.clip(m[out], *m_range)
    ce = np.clip(eta[out], *eta_range)
    return go.Scatter(x=cm, y=ce, mode="markers", name="outside the axes",
                      marker=dict(symbol="triangle-up", size=7, color="#d62728"),
                      customdata=np.column_stack([m[out], eta[out]]),
                      hovertemplate="outside: m %{customdata[0]:.0f} kg, "
                                    "η %{customdata[1]:.3f}<extra></extra>"), int(out.sum())
