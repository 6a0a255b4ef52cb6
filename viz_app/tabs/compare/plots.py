"""The overlays of the A/B compare (``viz_app.tabs.compare.panel``): profiles with bands, NIS/m,
and any history quantity of the two mass runs, on one axis."""

from __future__ import annotations

from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser.uplot as up
from plotly.subplots import make_subplots

from viz_app.shared.consistency_figures import NIS_FLOOR, WINDOW_S, innovations_of
from viz_app.shared.direction_axis import band_polygons, unwrapped_profile, with_breaks

STYLE = {"A": ("#ff7f0e", "rgba(255,127,14,0.18)", "dash"),
         "B": ("#1f77b4", "rgba(31,119,180,0.18)", "solid")}


def profile_figure(sides: list[Any], t: float) -> go.Figure:
    """Speed and direction of each side at ``t`` (unix s) with ±2σ bands."""
    fig = make_subplots(rows=1, cols=2, shared_yaxes=True, horizontal_spacing=0.05,
                        subplot_titles=("speed (m/s)", "from (deg)"))
    k_shown, axis = None, None
    for s in sides:
        est = s.wind
        if est is None:
            continue
        line, fill, dash = STYLE[s.label]
        k = int(np.clip(np.floor(t - est.t0), 0, est.n_steps - 1))
        k_shown = k
        p = est.at_seconds([k])
        alt = est.bins.altitude_ft
        s2, d2 = 2 * np.sqrt(p.speed_var[0]), 2 * np.sqrt(p.direction_var[0])
        # as the Wind tab draws them: no speed below 0, no jump where a profile turns past
        # north (both sides on the first one's direction window)
        d, axis = unwrapped_profile(p.direction_deg[0], d2, axis)
        sx, sy = p.speed_ms[0], alt
        bands = ((np.r_[np.maximum(sx - s2, 0.0), (sx + s2)[::-1]], np.r_[alt, alt[::-1]]),
                 band_polygons(d, d2, alt))
        for col, ((bx, by), (x, y)) in enumerate(zip(bands, ((sx, sy), with_breaks(d, alt)),
                                                     strict=True), start=1):
            fig.add_trace(go.Scatter(x=bx, y=by, fill="toself", fillcolor=fill,
                                     line=dict(width=0), hoverinfo="skip", showlegend=False),
                          1, col)
            fig.add_trace(go.Scatter(x=x, y=y, name=f"{s.label} ±2σ", showlegend=col == 1,
                                     line=dict(color=line, width=2, dash=dash)), 1, col)
    if axis is not None and axis.lo != 0.0:  # a window around north: its ticks mod 360
        fig.update_xaxes(**axis.layout(), row=1, col=2)
    fig.update_yaxes(title_text="altitude (ft)", row=1, col=1)
    title = "profiles A and B" + ("" if k_shown is None else f" at +{k_shown} s")
    fig.update_layout(margin=dict(l=45, r=10, t=45, b=10), height=330, uirevision="compare",
                      legend=dict(orientation="h", y=-0.12, font=dict(size=10)),
                      title=dict(text=title, font=dict(size=12), x=0.5, y=0.985))
    return fig


def nis_columns(sides: list[Any]) -> tuple[tuple[np.ndarray, ...], tuple[up.Series, ...]]:
    """Running 5-minute NIS/m of each side's filters on one time axis (minutes)."""
    tracks = []
    for s in sides:
        for name, inn in innovations_of(s.wind).items():
            if len(inn.k):
                tracks.append((s.label, name, np.asarray(inn.k, dtype=float),
                               np.maximum(inn.running(WINDOW_S)[0], NIS_FLOOR)))
    if not tracks:
        return (np.zeros(2), np.zeros(2)), (up.Series(label="min"), up.Series(label="NIS/m"))
    x = np.unique(np.concatenate([t[2] for t in tracks]))
    cols = [x / 60.0]
    series = [up.Series(label="min")]
    for label, name, k, v in tracks:
        y = np.full(x.size, np.nan)
        y[np.searchsorted(x, k)] = v
        cols.append(y)
        colour, _, dash = STYLE[label]
        series.append(up.Series(label=f"{label} {name}", stroke=colour, width=2 if
                                name in ("speed", "east") else 1,
                                dash=(6.0, 3.0) if dash == "dash" else (), spanGaps=True))
    cols.append(np.ones(x.size))
    series.append(up.Series(label="1", stroke="#444444", width=1, dash=(2.0, 3.0)))
    return tuple(cols), tuple(series)


def mass_columns(sides: list[Any], key: str, std: str | None, scale: float = 1.0
                 ) -> tuple[tuple[np.ndarray, ...], tuple[up.Series, ...], tuple[up.Band, ...]]:
    """One history quantity of both sides' mass runs (mean and ±2σ when ``std``), on one axis,
    multiplied by ``scale``."""
    runs = [(s.label, s.mass) for s in sides if s.mass is not None]
    if not runs:
        return (np.zeros(1), np.zeros(1)), (up.Series(label="t (s)"), up.Series(label=key)), ()
    x = np.unique(np.concatenate([np.asarray(r.history["t"], dtype=float) for _, r in runs]))
    cols: list[np.ndarray] = [x]
    series = [up.Series(label="t (s)")]
    bands = []
    for label, r in runs:
        t = np.asarray(r.history["t"], dtype=float)
        idx = np.searchsorted(x, t)

        def on_x(v: Any, idx: np.ndarray = idx) -> np.ndarray:
            y = np.full(x.size, np.nan)
            y[idx] = scale * np.asarray(v, dtype=float)
            return y

        colour, fill, dash = STYLE[label]
        mean = on_x(r.history[key])
        cols.append(mean)
        series.append(up.Series(label=f"{label}", stroke=colour, width=2, spanGaps=True,
                                dash=(6.0, 3.0) if dash == "dash" else ()))
        if std is not None:
            s2 = 2 * on_x(r.history[std])
            i = len(cols)
            cols += [mean - s2, mean + s2]
            series += [up.Series(label=f"{label} −2σ", stroke=fill, width=1, spanGaps=True),
                       up.Series(label=f"{label} +2σ", stroke=fill, width=1, spanGaps=True)]
            bands.append(up.Band(series=(i + 1, i), fill=fill))
    return tuple(cols), tuple(series), tuple(bands)


__all__ = ["STYLE", "mass_columns", "nis_columns", "profile_figure"]
