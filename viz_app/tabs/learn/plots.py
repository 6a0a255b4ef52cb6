"""The Learn tab's plots: the one-bin filter's estimate and band, the two-bin C and K, the
covariance P as a heat map, and the particle cloud before and after resampling.

Each function draws what it is given (lists of
:class:`viz_app.tabs.learn.lessons.first_steps.ScalarStep`,
snapshots of the core); none computes a filter step.
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from core.wind import WindSnapshot
from viz_app.tabs.learn.lessons.first_steps import ScalarStep
from viz_app.tabs.learn.lessons.resampling import CloudPair

FONT = dict(size=11)
# height / width of each plot: viser draws a plotly figure as wide as the panel and
# ``aspect`` times as high (PlotlyComponent.tsx)
ASPECT = {"scalar": 0.85, "two bins": 0.8, "covariance": 1.0, "cloud": 0.9}


def _layout(fig: go.Figure, title: str) -> go.Figure:
    fig.update_layout(title=dict(text=title, font=dict(size=12), x=0.5, xanchor="center",
                                 y=0.98, yanchor="top"),
                      margin=dict(l=55, r=15, t=45, b=40), font=FONT,
                      legend=dict(orientation="h", x=0.5, xanchor="center", y=-0.2,
                                  yanchor="top", font=dict(size=10)))
    return fig


def scalar_figure(steps: list[ScalarStep], report: float, p0: float) -> go.Figure:
    """x and ±2σ over the seconds: from x₀ and P₀ at 0 the band widens by Q over each second
    (the predict), then narrows at once at the report (the update); the reports as crosses."""
    t0, x0, sd0 = [0.0], [steps[0].x_prior], [np.sqrt(p0)]
    for s in steps:
        t0 += [s.k + 1.0, s.k + 1.0]  # predicted, then updated, at the report's second
        x0 += [s.x_prior, s.x]
        sd0 += [np.sqrt(s.p_prior), np.sqrt(s.p)]
    xa, sa = np.asarray(x0), 2.0 * np.asarray(sd0)
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=np.r_[t0, t0[::-1]], y=np.r_[xa - sa, (xa + sa)[::-1]],
                             fill="toself", fillcolor="rgba(31,119,180,0.2)",
                             line=dict(width=0), name="±2σ", hoverinfo="skip"))
    fig.add_trace(go.Scatter(x=t0, y=xa, mode="lines+markers", name="estimate x",
                             line=dict(color="#1f77b4", width=2), marker=dict(size=5)))
    fig.add_trace(go.Scatter(x=[s.k + 1.0 for s in steps], y=[report] * len(steps),
                             mode="markers", name="report y",
                             marker=dict(color="#ff7f0e", size=8, symbol="x")))
    fig.update_xaxes(title_text="second (the band widens by Q, then narrows at a report)",
                     dtick=1)
    fig.update_yaxes(title_text="wind speed (m/s)")
    return _layout(fig, "One bin: predict widens, update narrows")


def two_bin_figure(first: WindSnapshot, second: WindSnapshot) -> go.Figure:
    """C and K of the report between the bins, and K of the next report on the 0 ft bin."""
    bins = ["0 ft bin", "500 ft bin"]
    h = float(first.alt_ft[0])
    fig = go.Figure()
    fig.add_trace(go.Bar(x=bins, y=np.asarray(first.C[0]), name=f"C ({h:.0f} ft)",
                         marker_color="#7f7f7f"))
    fig.add_trace(go.Bar(x=bins, y=np.asarray(first.K[:, 0]), name=f"K ({h:.0f} ft)",
                         marker_color="#1f77b4"))
    fig.add_trace(go.Bar(x=bins, y=np.asarray(second.K[:, 0]), name="K (next, 0 ft)",
                         marker_color="#d62728"))
    fig.add_hline(y=0.0, line=dict(color="black", width=1))
    fig.update_layout(barmode="group")
    fig.update_yaxes(title_text="weight / gain")
    return _layout(fig, "Two bins: C, and the gain on each bin")


def covariance_figure(P: np.ndarray, alt_ft: np.ndarray, title: str) -> go.Figure:
    """P as a heat map, colours centred on 0 and scaled by the largest off-diagonal."""
    P = np.asarray(P, dtype=float)
    off = np.abs(P - np.diag(np.diag(P))).max()
    lim = float(off) if off > 0 else float(np.abs(P).max() or 1.0)
    labels = [f"{a:.0f}" for a in alt_ft]
    fig = go.Figure(go.Heatmap(
        z=P, x=labels, y=labels, zmid=0.0, zmin=-lim, zmax=lim, colorscale="RdBu_r",
        colorbar=dict(title=dict(text="(m/s)²", side="right"), thickness=12),
        hovertemplate="P[%{y} ft, %{x} ft] = %{z:.4g}<extra></extra>"))
    fig.update_xaxes(title_text="bin (ft)", tickangle=-90, tickfont=dict(size=9))
    fig.update_yaxes(title_text="bin (ft)", tickfont=dict(size=9))
    return _layout(fig, title)


def cloud_figure(pair: CloudPair) -> go.Figure:
    """The shown particles in (m, η) before resampling (colour: weight) and after (size:
    copies), with the m–η ridge through the cloud's mean when known."""
    fig = make_subplots(rows=1, cols=2, shared_yaxes=True, horizontal_spacing=0.06,
                        subplot_titles=("before: colour = weight", pair.after_title))
    fig.add_trace(go.Scattergl(
        x=pair.mass_kg, y=pair.eta, mode="markers", showlegend=False,
        marker=dict(size=4, color=pair.weight, colorscale="Viridis", cmin=0.0, cmax=1.0)),
        1, 1)
    size = 3.0 + 9.0 * np.sqrt(pair.copies / max(float(pair.copies.max(initial=1.0)), 1.0))
    fig.add_trace(go.Scattergl(x=pair.after_mass_kg, y=pair.after_eta, mode="markers",
                               showlegend=False,
                               marker=dict(size=size, color="#1f77b4", opacity=0.5)), 1, 2)
    if pair.ridge is not None:
        for col in (1, 2):
            fig.add_trace(go.Scatter(x=pair.ridge[0], y=pair.ridge[1], mode="lines",
                                     line=dict(color="#ff7f0e", dash="dash"),
                                     name="m–η ridge", showlegend=col == 1), 1, col)
    fig.update_xaxes(title_text="m (kg)", tickformat="~s", nticks=4)
    fig.update_yaxes(title_text="η", row=1, col=1)
    fig.update_annotations(font=dict(size=11))
    return _layout(fig, "The cloud before and after resampling")


__all__ = ["cloud_figure", "covariance_figure", "scalar_figure", "two_bin_figure"]
