"""Every trace of every plotly figure a tab shows is keyed: a legend entry, a twin of one (the
direction panel beside the speed panel), a colour bar, bars on labelled axes, or words in the
figure's title."""

from __future__ import annotations

from typing import Any

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, tab, wait_for
from viz_app.server.serve import build_app


def _style(t: Any) -> tuple:
    line = getattr(t, "line", None)
    marker = getattr(t, "marker", None)
    colour = getattr(marker, "color", None)
    return (getattr(line, "color", None), getattr(line, "dash", None),
            getattr(t, "fillcolor", None), colour if isinstance(colour, str) else None)


def unkeyed(fig: Any) -> list[str]:
    """The traces of ``fig`` nothing on the figure explains."""
    title = str(fig.layout.title.text or "")
    shown = [t for t in fig.data if t.name and t.showlegend is not False]
    styles = {_style(t) for t in shown}
    out = []
    for i, t in enumerate(fig.data):
        marker = getattr(t, "marker", None)
        scaled = bool(getattr(t, "showscale", None)) or (
            marker is not None and getattr(marker, "colorbar", None) is not None
            and getattr(marker, "colorscale", None) is not None)
        if t in shown or scaled or (t.showlegend is False and _style(t) in styles):
            continue
        if t.type == "bar" and fig.layout.xaxis.title.text is not None:
            continue
        if t.type == "heatmap" and "density" in title:
            continue
        out.append(f"trace {i} ({t.type}, name {t.name!r})")
    return out


def test_every_trace_is_keyed_on_the_sample_and_a_dense_cloud() -> None:
    for particles in (2_000, 100_000):  # 100k: the cloud's density layer under the points
        app = build_app(args_for(SAMPLES / "sample.csv", particles=particles))
        try:
            with tab(app) as s:
                wait_for(lambda s=s: s.mass.runner.done, 180)
                with s.lock:
                    s.mass.panel.show_posterior.value = True
                wait_for(lambda s=s: s.mass.runner.posterior is not None, 180)
                s.mass.show()
                figures = [p.figure for p in s.plots() if hasattr(p, "figure")]
                assert len(figures) >= 2
                bad = {fig.layout.title.text: unkeyed(fig) for fig in figures if unkeyed(fig)}
                assert not bad, bad
        finally:
            app.stop()


def test_the_check_finds_an_unkeyed_trace() -> None:
    import plotly.graph_objects as go

    fig = go.Figure([go.Scatter(x=[1], y=[1], name="a"), go.Scatter(x=[2], y=[2], mode="markers")])
    assert unkeyed(fig) == ["trace 1 (scatter, name None)"]
