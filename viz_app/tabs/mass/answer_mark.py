"""The answer on the particle cloud: where a posterior answers (a climb first seen in the air),
its mean and ±2σ in m and η are drawn on the cloud, so the answer the status gives in bold and
the cloud the filter left can be seen side by side."""

from __future__ import annotations

import plotly.graph_objects as go

from core.mass import SegmentPosterior

ANSWER = "#111111"


def answer_trace(post: SegmentPosterior, words: str) -> go.Scatter:
    """A black diamond at the posterior's mean with its ±2σ bars; ``words`` say which answers."""
    return go.Scatter(
        x=[post.mass_kg], y=[post.eta_mean], mode="markers", name=f"answer: {words}",
        marker=dict(symbol="diamond", size=11, color=ANSWER, line=dict(color="white", width=1)),
        error_x=dict(type="data", array=[2.0 * post.mass_std_kg], color=ANSWER, thickness=1.5),
        error_y=dict(type="data", array=[2.0 * post.eta_std], color=ANSWER, thickness=1.5),
        hovertemplate=f"answer ({words}): m %{{x:,.0f}} kg, η %{{y:.3f}} ±2σ<extra></extra>")
