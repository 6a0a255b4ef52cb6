"""The Compare tab (A/B) against a real (headless) viser server, with the core run
independently as the oracle."""

from __future__ import annotations

import re

from core.mass.estimate import estimate_mass, prepare_mass_run, run_prepared
from core.wind.estimate import WindSettings, estimate_wind
from tests.viz_app.conftest import FIRST_50S
from viz_app.tabs.compare.panel import ComparePanel, score_rows

MATH = re.compile(r"<math\b.*?</math>", re.S)


def test_compare_runs_both_sides_with_the_same_seed(server, climb, schiphol_flight,
                                                    schiphol_wind) -> None:
    calls = []

    def run_mass(settings, wind, progress):
        calls.append(settings)
        run = prepare_mass_run(climb, target="5ab737", segment=FIRST_50S, **settings)
        return run_prepared(run, progress)

    panel = ComparePanel(server.gui, run_mass)
    a_mass = {"noise_model": "n3", "particles": 4000, "seed": 3}
    panel.pin_a(schiphol_wind, schiphol_wind.settings, a_mass)
    assert panel.wait(120)
    b_settings = WindSettings(r_alt=12.5, alpha=0.25)
    b_wind = estimate_wind(schiphol_flight, b_settings)
    panel.set_b(b_wind, b_settings, {"noise_model": "n1", "particles": 4000, "seed": 9})
    assert panel.wait(120)
    assert calls == [a_mass, {"noise_model": "n1", "particles": 4000, "seed": 3}]  # A's seed
    a, b = panel.a, panel.b
    oracle = estimate_mass(climb, target="5ab737", segment=FIRST_50S, noise_model="n1",
                           particles=4000, seed=3)
    assert b.mass.mass_kg == oracle.mass_kg and b.mass.log_evidence == oracle.log_evidence
    rows = {name: (va, vb, better) for name, va, vb, better in score_rows(a, b)}
    assert rows["wind log-likelihood"][:2] == (f"{schiphol_wind.log_likelihood:,.1f}",
                                               f"{b_wind.log_likelihood:,.1f}")
    assert rows["log evidence"][2] is True  # n3 (true) beats n1 on an n3 flight
    assert rows["fits its data"][:2] == ("yes", "no: collapsed cloud" if oracle.collapsed
                                         else "no: under 85 % inside")  # n1 is too narrow
    assert oracle.collapsed or oracle.misfits
    assert "**" in panel.table.content and "seed 3" in panel.table.content
    # the overlays hold both sides: mean and ±2σ of A and B
    labels = [s["label"] for s in panel.mass.series]
    assert labels == ["t (s)", "A", "A −2σ", "A +2σ", "B", "B −2σ", "B +2σ"]
    assert len(panel.mass.bands) == 2
    assert {s["label"] for s in panel.nis.series} >= {"A speed", "B speed", "A direction"}
    profile_names = {tr.name for tr in panel.profiles.figure.data if tr.name}
    assert profile_names == {"A ±2σ", "B ±2σ"}
    # unchanged mass settings: no new run; clearing A stops the comparison
    panel.set_b(b_wind, b_settings, {"noise_model": "n1", "particles": 4000, "seed": 9})
    assert panel.wait(10) and len(calls) == 2
    panel.clear_a()
    assert panel.a is None and "Nothing pinned" in panel.table.content


def test_the_profiles_are_drawn_as_the_wind_tab_draws_them() -> None:
    """On the QAR climb, whose calm upper winds turn past north: no direction line crosses the
    plot, both sides share one 360° window, and no speed band goes below 0."""
    import numpy as np

    from core.flight import load_flight
    from tests.conftest import SAMPLES
    from viz_app.tabs.compare.panel import Side
    from viz_app.tabs.compare.plots import profile_figure

    a_wind = estimate_wind(load_flight(SAMPLES / "climb_qar_a320.csv"))
    b_wind = estimate_wind(load_flight(SAMPLES / "climb_qar_a320.csv"), WindSettings(r_alt=5.0))
    sides = [Side("A", a_wind.settings, a_wind, None), Side("B", b_wind.settings, b_wind, None)]
    fig = profile_figure(sides, a_wind.t0 + a_wind.n_steps - 1)
    lo, hi = fig.layout.xaxis2.range
    assert hi - lo == 360.0
    lines = [tr for tr in fig.data if tr.xaxis == "x2" and tr.fill is None]
    assert len(lines) == 2
    for tr in lines:
        x = np.asarray(tr.x, dtype=float)
        steps = np.diff(x)
        assert np.all(np.abs(steps[np.isfinite(steps)]) < 180.0)
        assert np.all((x[np.isfinite(x)] >= lo) & (x[np.isfinite(x)] <= hi))
    speed_bands = [tr for tr in fig.data if tr.xaxis == "x" and tr.fill == "toself"]
    assert all(np.nanmin(np.asarray(tr.x, dtype=float)) >= 0.0 for tr in speed_bands)
