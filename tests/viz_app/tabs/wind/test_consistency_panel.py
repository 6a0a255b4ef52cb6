"""The Wind tab's consistency folder against a real (headless) viser server, with the core run
independently as the oracle."""

from __future__ import annotations

import re

import numpy as np
from scipy.stats import chi2

from viz_app.tabs.wind.consistency_panel import WindConsistencyPanel

MATH = re.compile(r"<math\b.*?</math>", re.S)


def test_wind_panel_draws_the_cores_nis_and_band(server, schiphol_wind) -> None:
    panel = WindConsistencyPanel(server.gui)
    panel.set_estimate(schiphol_wind, schiphol_wind.t0 + 1800.0)
    inn = schiphol_wind.runs["speed"].innovations()
    data = panel.nis.data
    m = inn.m.astype(float)
    assert np.allclose(data[0], inn.k / 60.0)
    assert np.allclose(data[1], np.maximum(chi2.ppf(0.025, inn.m) / m, 1e-3))  # scipy oracle
    assert np.allclose(data[2], chi2.ppf(0.975, inn.m) / m)
    assert np.allclose(data[3], np.maximum(inn.nis / m, 1e-3))
    labels = [s["label"] for s in panel.nis.series]
    assert labels[3:5] == ["speed NIS/m", "direction NIS/m"] and len(data) == len(labels)
    text = panel.numbers.content
    assert f"{schiphol_wind.log_likelihood:,.1f}" in text
    c = schiphol_wind.consistency()["speed"]
    assert f"| speed | {c.nis_mean:.2f} | {100 * c.nis_inside_95:.0f} % |" in text
    panel.tuning(0.4, "fitting…")
    assert panel.tune.disabled and panel.tune_progress.visible
    panel.tuning(None, "done")
    assert not panel.tune.disabled and not panel.tune_progress.visible


def test_a_verdict_line_only_where_a_filter_is_far_from_one() -> None:
    from types import SimpleNamespace

    from viz_app.shared.consistency_figures import verdict

    def run(nis: float) -> SimpleNamespace:
        return SimpleNamespace(summary=lambda: SimpleNamespace(nis_mean=nis))

    assert verdict({"speed": run(1.1), "direction": run(0.7)}) == ""
    low = verdict({"speed": run(0.15), "direction": run(0.9)})
    assert "More cautious" in low and "speed 0.15" in low and "Tune from data" in low
    high = verdict({"speed": run(3.2), "direction": run(0.2)})
    assert "Overconfident" in high and "speed 3.20" in high
