"""The Mass tab's consistency folder: the running log evidence, the share of observations inside
the predictive 95 % interval, and the evidence of n1–n4 after a run
(figures: ``viz_app/shared/consistency_figures.py``)."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser.uplot as up

from core.mass import MISFIT_INSIDE
from viz_app.shared.consistency_figures import evidence_figure, mass_consistency_history
from viz_app.shared.uplots import add_uplot


class MassConsistencyPanel:
    """Log evidence and coverage over time, and the evidence of n1–n4 (module docstring)."""

    def __init__(self, gui: Any) -> None:
        self.gui = gui
        self._lock = threading.Lock()
        self.evidence_plot = add_uplot(gui, (np.zeros(1),) * 2,
            (up.Series(label="t (s)"),
             up.Series(label="log evidence", stroke="#6a3d9a", width=2)),
            title="Log evidence log p̂(y₁:ₜ | y₀) (higher: the data fit the model better)",
            scales={"x": up.Scale(time=False)},
            axes=(up.Axis(label="t (s)"), up.Axis(size=62)), aspect=2.0)
        self.coverage_plot = add_uplot(gui, (np.zeros(1),) * 5,
            (up.Series(label="t (s)"),
             up.Series(label="this step", stroke="#1f77b4", width=0,
                       points=up.Series_Points(show=True, size=4, fill="#1f77b4")),
             up.Series(label="running", stroke="#1f77b4", width=2),
             up.Series(label="95 %", stroke="#d62728", width=1, dash=(4.0, 4.0)),
             up.Series(label="does not fit below", stroke="#ff7f0e", width=1,
                       dash=(2.0, 3.0))),
            title="Observations inside the predictive 95 % interval (share)",
            scales={"x": up.Scale(time=False), "y": up.Scale(range=(0.0, 1.05))}, aspect=2.0)
        self.models_status = gui.add_markdown("*Evidence for n1–n4: after the run.*")
        self.models_progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.models_plot = gui.add_plotly(go.Figure(), aspect=0.85,
                                          config={"displayModeBar": False}, visible=False)
        self.evidence: dict | None = None

    def show(self, snapshots: list, upto: int) -> None:
        with self._lock:
            if not snapshots:
                return
            h = mass_consistency_history(snapshots, int(np.clip(upto, 0, len(snapshots) - 1)))
            self.evidence_plot.data = (h["t"], h["log_evidence"])
            self.coverage_plot.data = (h["t"], h["inside"], h["inside_running"],
                                       np.full(h["t"].size, 0.95),
                                       np.full(h["t"].size, MISFIT_INSIDE))  # core.mass.misfit

    def models_running(self, done: int, total: int) -> None:
        with self._lock:
            self.models_progress.visible = True
            self.models_progress.value = 100.0 * done / max(total, 1)
            self.models_status.content = (f"*Evidence for n1–n4: running the other noise "
                                          f"models, step {done} of {total}…*")

    def show_models(self, evidence: dict | None, running: str | None = None) -> None:
        """The four models' numbers (``MassEstimate.evidence``); None: clear."""
        with self._lock:
            self.evidence = evidence
            self.models_progress.visible = False
            if not evidence:
                self.models_plot.visible = False
                self.models_status.content = "*Evidence for n1–n4: after the run.*"
                return
            self.models_plot.figure = evidence_figure(evidence, running)
            self.models_plot.visible = True
            best = max(evidence, key=lambda n: evidence[n]["log_evidence"])
            rows = ", ".join(f"{n} {v['log_evidence']:,.1f}" for n, v in evidence.items())
            self.models_status.content = (
                f"**Evidence for n1–n4:** {rows}. Highest: **{best}** (a difference of a few "
                "units is already a strong preference).")
