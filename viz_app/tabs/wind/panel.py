"""The wind panel: the estimated profile, P over time, and the paper's Fig. 12 for one bin.

Reads only :class:`core.wind.estimate.WindEstimate` and its runs' snapshots.

- Profile (plotly): speed and direction FROM against altitude at the current second, a ±2σ band
  from the diagonal of P, the power-law prior (the run's initial state x0, eq. 1), the
  observations of the last ``RECENT_S`` seconds, and the truth when the file has one.
Both uPlots have the file's span as a fixed x range (minutes since its first report) and are
built with their final series, scales and axes: later only their data change (and σ's series
when the bins do). viser's client carries a plot's relative x zoom over from one chart to the
next when options change; with an auto-ranged x scale a chart rebuilt while data were still
arriving came up spanning 0 to ~86,400,000 (a degenerate range's fallback, proportionally
carried over), so no time plot here relies on auto-ranging its x axis.

- σ over time (uPlot): √P_jj of every bin against time, one trace per bin coloured by altitude
  (uncertainty grows by Q each second, eq. 12, and drops where reports arrive).
- Fig. 12 (uPlot): for the chosen bin j, at every second with observations touching it, the
  innovation e (eq. 9) of the observation with the largest weight C_ij on that bin, and its
  Kalman gain K_ji (eq. 14) on that bin, of the speed filter (or the east filter).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import plotly.graph_objects as go
import viser
import viser.uplot as up
from plotly.subplots import make_subplots

from core.wind import WindEstimate
from viz_app.scene.geometry import altitude_rgb
from viz_app.shared.direction_axis import band_polygons, unwrapped_profile, with_breaks
from viz_app.shared.uplots import LEGEND, add_uplot

RECENT_S = 300.0
MAX_TIME_POINTS = 400


@dataclass(frozen=True)
class WindTruth:
    """A reference profile to compare against (e.g. the simulator's wind), per altitude."""

    alt_ft: np.ndarray
    speed_ms: np.ndarray
    direction_deg: np.ndarray


def _rgb(c: np.ndarray) -> str:
    return f"rgb({int(c[0])},{int(c[1])},{int(c[2])})"


def time_scale(span_min: float) -> up.Scale:
    """A fixed x range of ``span_min`` minutes (never auto-ranged: see the module's notes)."""
    hi = max(float(span_min), 1.0 / 60.0)
    return up.Scale(time=False, auto=False, range=(0.0, hi), min=0.0, max=hi)


def _sigma_series(alts: np.ndarray) -> tuple[up.Series, ...]:
    return (up.Series(label="min"), *(
        up.Series(label=f"{a:.0f} ft", stroke=_rgb(c), width=1.2)
        for a, c in zip(alts, altitude_rgb(alts), strict=True)))


class WindPanel:
    """Widgets of the wind panel in the current GUI container; ``t_start`` and ``span_s``:
    the file's first report (unix s) and its span (s), the time plots' fixed x range."""

    def __init__(self, gui: viser.GuiApi, bins_ft: np.ndarray, t_start: float = 0.0,
                 span_s: float = 3600.0) -> None:
        self.gui = gui
        self.t_start, self.span_min = float(t_start), float(span_s) / 60.0
        x = np.array([0.0, self.span_min])
        nan = np.full(2, np.nan)
        self.profile = gui.add_plotly(go.Figure(), aspect=1.0,
                                      config={"displayModeBar": False})
        self._sigma_alts = np.asarray(bins_ft, dtype=float)
        self.sigma = add_uplot(gui, (x, *([nan] * len(bins_ft))), _sigma_series(self._sigma_alts),
            title="√P per bin over time (m/s)", aspect=1.6,
            scales={"x": time_scale(self.span_min)}, legend=LEGEND,
            axes=(up.Axis(label="minutes since the first report", space=50),
                  up.Axis(size=45)))
        self.bin = gui.add_dropdown("Bin for Fig. 12 (ft)", [f"{a:.0f}" for a in bins_ft],
                                    initial_value=f"{bins_ft[min(4, len(bins_ft) - 1)]:.0f}")
        self.fig12 = add_uplot(gui, (x, nan, nan),
            (up.Series(label="min"),
             up.Series(label="e (m/s)", stroke="#1f77b4", width=0,
                       points=up.Series_Points(show=True, size=3, fill="#1f77b4")),
             up.Series(label="K", stroke="#d62728", scale="K", width=1.5)),
            title="Innovation e and gain K on the bin above (Fig. 12)", aspect=1.4,
            scales={"x": time_scale(self.span_min), "K": up.Scale(auto=False, range=(0.0, 1.0))},
            axes=(up.Axis(label="minutes since the first report", space=60),
                  up.Axis(label="e (m/s)", size=45, space=40),
                  up.Axis(scale="K", side=1, label="K", size=40, space=40,
                          grid=up.Axis_Grid(show=False))))
        self.revision = 0  # bumped on every profile redraw (tests read it)

    # --- time-independent views of one estimate -------------------------------------------

    def set_estimate(self, est: WindEstimate) -> None:
        """Redraw the time-series plots for a new estimate."""
        step = max(1, est.n_steps // MAX_TIME_POINTS)
        k = np.arange(0, est.n_steps, step, dtype=np.int64)
        key = "speed" if "speed" in est.runs else "east"
        _, var = est.runs[key].states_at(k)
        alts = np.asarray(est.bins.altitude_ft, dtype=float)
        if not np.array_equal(alts, self._sigma_alts):  # a new bin width: new series
            self._sigma_alts = alts
            self.sigma.series = _sigma_series(alts)
        self.sigma.data = (self.minutes(est, k), *np.sqrt(var).T)
        self.bin.options = [f"{a:.0f}" for a in alts]
        if self.bin.value not in self.bin.options:
            self.bin.value = self.bin.options[min(4, len(alts) - 1)]
        self.show_fig12(est)

    def show_fig12(self, est: WindEstimate) -> None:
        j = int(np.argmin(np.abs(est.bins.altitude_ft - float(self.bin.value))))
        key = "speed" if "speed" in est.runs else "east"
        run = est.runs[key]
        t, e, K = [], [], []
        for snap in run.update_snapshots():  # one pass over the run, in order
            k = snap.k
            w = snap.C[:, j]
            if not (w > 0).any():
                continue
            i = int(np.argmax(w))
            t.append(k)
            e.append(float(snap.e[i]))
            K.append(float(snap.K[j, i]))
        if not t:  # no report touches this bin: an empty plot over the file's span
            self.fig12.data = (np.array([0.0, self.span_min]), np.full(2, np.nan),
                               np.full(2, np.nan))
            return
        self.fig12.data = (self.minutes(est, np.array(t)), np.array(e), np.array(K))

    def minutes(self, est: WindEstimate, k: np.ndarray) -> np.ndarray:
        """Seconds ``k`` of the estimate as minutes since the file's first report, within
        the plots' fixed x range."""
        m = (est.t0 + np.asarray(k, dtype=float) - self.t_start) / 60.0
        return np.clip(m, 0.0, self.span_min)

    # --- the profile at one second ----------------------------------------------------------

    def show(self, est: WindEstimate, t: float, truth: WindTruth | None = None) -> None:
        """Redraw the profile at time ``t`` (unix s)."""
        k = int(np.clip(np.floor(t - est.t0), 0, est.n_steps - 1))
        p = est.at_seconds([k])
        alt = est.bins.altitude_ft
        s, s2 = p.speed_ms[0], 2 * np.sqrt(p.speed_var[0])
        d2 = 2 * np.sqrt(p.direction_var[0])
        d, axis = unwrapped_profile(p.direction_deg[0], d2)  # no jump where it turns past north
        fig = make_subplots(rows=1, cols=2, shared_yaxes=True, horizontal_spacing=0.05,
                            subplot_titles=("speed (m/s)", "from (deg)"))
        band = dict(fill="toself", line=dict(width=0), hoverinfo="skip")
        low = np.maximum(s - s2, 0.0)  # a speed is never below 0
        fig.add_trace(go.Scatter(x=np.r_[low, (s + s2)[::-1]], y=np.r_[alt, alt[::-1]],
                                 fillcolor="rgba(31,119,180,0.2)", name="±2σ", **band), 1, 1)
        bx, by = band_polygons(d, d2, alt)
        fig.add_trace(go.Scatter(x=bx, y=by, fillcolor="rgba(31,119,180,0.2)",
                                 showlegend=False, **band), 1, 2)
        prior = self._prior(est)
        if prior is not None:
            fig.add_trace(go.Scatter(x=prior[0], y=alt, name="power-law prior",
                                     line=dict(color="grey", dash="dash")), 1, 1)
            fig.add_trace(go.Scatter(x=axis.place(prior[1]), y=alt, showlegend=False,
                                     line=dict(color="grey", dash="dash")), 1, 2)
        obs = est.observations
        lo, hi = np.searchsorted(obs.t, [t - RECENT_S, t], side="right")
        mk = dict(mode="markers", marker=dict(size=4, color="rgba(255,127,14,0.6)"))
        fig.add_trace(go.Scatter(x=obs.speed_ms[lo:hi], y=obs.alt_ft[lo:hi],
                                 name=f"reports, last {RECENT_S / 60:.0f} min", **mk), 1, 1)
        fig.add_trace(go.Scatter(x=axis.place(obs.direction_deg[lo:hi]), y=obs.alt_ft[lo:hi],
                                 showlegend=False, **mk), 1, 2)
        if truth is not None:
            fig.add_trace(go.Scatter(x=truth.speed_ms, y=truth.alt_ft, name="truth",
                                     line=dict(color="black", width=1)), 1, 1)
            x, y = with_breaks(axis.place(truth.direction_deg), truth.alt_ft)
            fig.add_trace(go.Scatter(x=x, y=y, showlegend=False,
                                     line=dict(color="black", width=1)), 1, 2)
        line = dict(color="#1f77b4", width=2)
        fig.add_trace(go.Scatter(x=s, y=alt, name="estimate x", line=line), 1, 1)
        x, y = with_breaks(d, alt)
        fig.add_trace(go.Scatter(x=x, y=y, showlegend=False, line=line), 1, 2)
        fig.update_yaxes(title_text="altitude (ft)", row=1, col=1)
        fig.update_xaxes(**axis.layout(), row=1, col=2)
        fig.update_annotations(font=dict(size=11))  # the subplot titles
        fig.update_layout(margin=dict(l=50, r=10, t=60, b=10), height=350,
                          legend=dict(orientation="h", y=-0.12, font=dict(size=10)),
                          uirevision="profile",
                          title=dict(text=self.title(est, t, k),
                                     font=dict(size=12), x=0.5, xanchor="center", y=0.98,
                                     yanchor="top"))
        self.profile.figure = fig
        self.revision += 1

    def title(self, est: WindEstimate, t: float, k: int) -> str:
        """"profile at +k s", and why when the clock is outside the filter's seconds."""
        at = f"profile at +{self.seconds(est, k)} s"
        if np.floor(t - est.t0) > est.n_steps - 1:
            return f"{at}: the filter's last second, no reports after it"
        if np.floor(t - est.t0) < 0:
            return f"{at}: the filter's first second, its first report after the clock"
        return at

    def seconds(self, est: WindEstimate, k: int) -> int:
        """Second ``k`` of the estimate as seconds since the file's first report."""
        return round(est.t0 + k - self.t_start)

    @staticmethod
    def _prior(est: WindEstimate) -> tuple[np.ndarray, np.ndarray] | None:
        if "speed" in est.runs:
            return est.runs["speed"].x0, est.runs["direction"].x0 % 360.0
        u, v = est.runs["east"].x0, est.runs["north"].x0
        return np.hypot(u, v), np.degrees(np.arctan2(-u, -v)) % 360.0
