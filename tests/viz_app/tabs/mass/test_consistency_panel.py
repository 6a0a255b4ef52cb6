"""The Mass tab's evidence and coverage folder against a real (headless) viser server, with the
core run independently as the oracle."""

from __future__ import annotations

import re

import numpy as np
import pytest

from core.mass import MISFIT_INSIDE
from core.mass.estimate import estimate_mass
from tests.viz_app.conftest import FIRST_50S
from viz_app.shared.consistency_figures import evidence_figure, mass_consistency_history
from viz_app.tabs.mass.consistency_panel import MassConsistencyPanel

MATH = re.compile(r"<math\b.*?</math>", re.S)


def test_mass_panel_reads_the_snapshots_evidence(server, snapshots) -> None:
    panel = MassConsistencyPanel(server.gui)
    panel.show(snapshots, len(snapshots) - 1)
    _t, ev = panel.evidence_plot.data
    total = sum(s.consistency.log_evidence for s in snapshots)
    assert ev[0] == 0.0 and ev[-1] == pytest.approx(total)
    cov = panel.coverage_plot.data
    seen = sum(s.consistency.observed for s in snapshots)
    inside = sum(s.consistency.inside for s in snapshots)
    assert cov[2][-1] == pytest.approx(inside / seen)
    assert np.isnan(cov[1][0])  # the initial cloud is not weighed
    assert np.all(cov[3] == 0.95) and np.all(cov[4] == MISFIT_INSIDE)  # the misfit rule's line
    h = mass_consistency_history(snapshots, 10)
    assert h["t"].size == 11


def test_evidence_bars_put_the_best_at_zero(server, climb) -> None:
    est = estimate_mass(climb, target="5ab737", segment=FIRST_50S, particles=1500,
                        noise_model="evidence")
    fig = evidence_figure(est.evidence, est.noise_model)
    gap = np.asarray(fig.data[0].x)
    ev = np.array([est.evidence[n]["log_evidence"] for n in est.evidence])
    assert np.allclose(gap, ev.max() - ev + 1.0)
    assert est.noise_model == "n3" and f"{est.noise_model} ★" in fig.data[0].y
    assert sorted(shape.x0 for shape in fig.layout.shapes) == [100 * MISFIT_INSIDE, 95.0]
    panel = MassConsistencyPanel(server.gui)
    panel.show_models(est.evidence, est.noise_model)
    assert panel.models_plot.visible and "Highest: **n3**" in panel.models_status.content
