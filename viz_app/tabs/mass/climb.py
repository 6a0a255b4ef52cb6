"""The whole climb's ridges under the Mass tab's cloud (``core.mass.climb_posterior``).

A box "Whole climb: every piece's ridge"; ticked, the tab computes the climb's posterior once
its run is done (through the run cache: once for every tab) and this panel draws, over the
mass at lift-off, each 120-s piece's most likely η at each mass, coloured from dark (low
pieces) to light (high ones), the whole climb's mean ±2σ as a black bar, and the truth when
the file has it (a recorded mass without η, named so, is drawn at the answer's η). Where the
lines cross is the mass the climb says; lines that run parallel (a fast jet) or cross all over
(a thrust model whose error changes along the climb) say why the bar is wide. Reads what the
core computed only.
"""

from __future__ import annotations

import threading

import numpy as np
import plotly.graph_objects as go
import viser

from core.mass import ClimbPosterior

# dark to light by the piece's altitude (viridis' ends and middle)
LOW, MID, HIGH = (68, 1, 84), (33, 145, 140), (253, 231, 37)


def altitude_colour(frac: float) -> str:
    """rgb() along LOW → MID → HIGH for ``frac`` in [0, 1]."""
    f = float(np.clip(frac, 0.0, 1.0))
    a, b, u = (LOW, MID, 2 * f) if f <= 0.5 else (MID, HIGH, 2 * f - 1)
    return "rgb({},{},{})".format(*(round(x + (y - x) * u) for x, y in zip(a, b, strict=True)))


def ridges_figure(post: ClimbPosterior | None, note: str = "",
                  truth_eta: float | None = None) -> go.Figure:
    """Each piece's ridge over the mass at lift-off, the posterior's ±2σ, the truth."""
    fig = go.Figure()
    title = "Whole climb: each piece's m–η ridge"
    if post is None:
        fig.update_layout(title=dict(text=f"{title}<br><sub>{note or 'not computed'}</sub>",
                                     font=dict(size=13), x=0.5, xanchor="center"))
        return fig
    alts = np.asarray(post.piece_altitude_ft, dtype=float)
    span = max(float(np.ptp(alts)), 1.0)
    for piece, alt in zip(post.piece_posteriors, alts, strict=True):
        m, e = piece.ridge(share=0.0)
        fig.add_trace(go.Scatter(x=m, y=e, mode="lines", name=f"{alt:,.0f} ft",
                                 line=dict(color=altitude_colour((alt - alts.min()) / span),
                                           width=1.5)))
    lo, hi = post.mass_kg - 2 * post.mass_std_kg, post.mass_kg + 2 * post.mass_std_kg
    fig.add_trace(go.Scatter(x=[lo, hi], y=[post.eta, post.eta], mode="lines",
                             name="whole climb ±2σ", line=dict(color="black", width=5)))
    if post.truth_mass_kg is not None:
        fig.add_trace(go.Scatter(x=[post.truth_mass_kg],
                                 y=[post.eta if truth_eta is None else truth_eta],
                                 mode="markers",
                                 name="truth" if truth_eta is not None else "recorded mass",
                                 marker=dict(symbol="star", size=14, color="crimson")))
    sub = (f"{len(post.pieces)} pieces: {post.mass_kg:,.0f} ± {2 * post.mass_std_kg:,.0f} kg "
           f"(±2σ) at lift-off, η {post.eta:.3f}; "
           + (f"σ_piece {post.piece_thrust_error:g}" if post.piece_thrust_error is not None
              else f"σ_piece ≈ {post.likeliest_piece_error:g} from the ridges' spread"
              if post.piece_error_told else "σ_piece: the ridges' spread does not tell"))
    fig.update_layout(title=dict(text=f"{title}<br><sub>{sub}</sub>", font=dict(size=13),
                                 x=0.5, xanchor="center"),
                      margin=dict(l=55, r=10, t=70, b=45), showlegend=True,
                      legend=dict(font=dict(size=9)),
                      xaxis_title="mass at lift-off (kg)", yaxis_title="η",
                      yaxis=dict(range=[post.eta - 0.12, post.eta + 0.12]))
    return fig


class ClimbPanel:
    """The box and the figure of the whole climb's ridges (drawn while the box is ticked)."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self._lock = threading.Lock()
        self.show_climb = gui.add_checkbox(
            "Whole climb: every piece's ridge", False,
            hint="Each 120-s piece of the climb has its own m–η ridge; where they cross is the "
                 "mass the whole climb says (about 0.4 s a piece to compute)")
        # while nothing is computed: a line of text, not an empty plot with placeholder axes
        self.note = gui.add_markdown("", visible=False)
        self.plot = gui.add_plotly(ridges_figure(None), aspect=1.1, visible=False,
                                   config={"displayModeBar": False})
        self.drawn: tuple[int, str] | None = None  # what the figure shows (id of the posterior)

    def show(self, post: ClimbPosterior | None, note: str, truth_eta: float | None) -> None:
        """Draw ``post`` (or ``note``) while ticked; hide the figure when not."""
        with self._lock:
            ticked = bool(self.show_climb.value)
            self.plot.visible = ticked and post is not None
            self.note.visible = ticked and post is None
            self.note.content = f"*Whole climb's ridges: {note or 'computing…'}*"
            key = (id(post), note)
            if not ticked or post is None or key == self.drawn:
                return
            self.plot.figure = ridges_figure(post, note, truth_eta)
            self.drawn = key
