"""The noise-model tools in a real session (headless viser server, websocket clients): the
consistency panels follow the sliders, the evidence of n1–n4 after a run, the A/B compare tab.
The oracle is the core run independently with the same settings."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from core.flight import load_flight
from core.mass.estimate import estimate_mass
from core.wind.estimate import estimate_wind
from tests.viz_app.conftest import args_for, tab, wait_for
from viz_app.server.serve import build_app
from viz_app.tabs.learn.tab import CONSISTENCY_STAGE


def click(handle) -> None:
    """What a browser click does: the button's callbacks, in this thread."""
    for cb in list(handle._impl.update_cb):
        cb(None)


@contextmanager
def after_tuning(path: Path, timeout: float, **kw) -> Iterator[tuple]:
    """A tab on ``path`` whose Tune from data has run: (the app, the session, its wind
    settings before the click)."""
    app = build_app(args_for(path, **kw))
    try:
        with tab(app) as s:
            start = s.wind.settings
            click(s.noise_tools.wind_panel.tune)
            wait_for(lambda: not s.noise_tools.tune_thread.is_alive(), timeout=timeout)
            yield app, s, start
    finally:
        app.stop()


@pytest.fixture(scope="module")
def climb_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from core.mass.simulate import simulate_climb

    df = simulate_climb("A320", 65000.0, 0.96, noise="n2", seed=3, duration_s=60,
                        wind=(5.0, -3.0))
    path = tmp_path_factory.mktemp("sim") / "climb.csv"
    df.drop(columns=["nacp", "nacv"]).to_csv(path, index=False)  # auto: n3
    return path


@pytest.fixture(scope="module")
def climb_app(climb_file: Path):
    app = build_app(args_for(climb_file, particles=1000))
    yield app
    app.stop()


def finished(s) -> bool:
    r = s.mass.runner
    return not r.running and r.done


def test_wind_consistency_follows_the_sliders(climb_app) -> None:
    with tab(climb_app) as s:
        s.wind.controls.alpha.value = 2.0
        oracle = estimate_wind(climb_app.data.flight, s.wind.settings, climb_app.data.own)
        inn = oracle.runs["speed"].innovations()
        panel = s.noise_tools.wind_panel
        assert np.allclose(panel.nis.data[3], np.maximum(inn.nis / inn.m, 1e-3))
        assert f"{oracle.log_likelihood:,.1f}" in panel.numbers.content


@pytest.mark.montecarlo  # an outcome over seeds: `make test-cpu` reruns it
def test_evidence_of_the_four_models_after_a_run(climb_app, climb_file: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    with tab(climb_app) as s:
        wait_for(lambda: finished(s), timeout=60)
        wait_for(lambda: s.noise_tools.evidence is not None, timeout=60)
        ev = s.noise_tools.evidence
        assert list(ev) == ["n1", "n2", "n3", "n4"] and s.mass.runner.params.noise.name == "n3"
        assert s.noise_tools.mass_panel.models_plot.visible
        own = sum(x.consistency.log_evidence for x in s.mass.runner.snapshots)
        assert ev["n3"]["log_evidence"] == pytest.approx(own)
        flight = load_flight(climb_file)
        n2 = estimate_mass(flight, noise_model="n2", particles=1000, seed=0,
                           wind_profile=s.wind.estimate)
        assert ev["n2"]["log_evidence"] == n2.log_evidence  # same seed and data: same run
        assert max(ev, key=lambda n: ev[n]["log_evidence"]) == "n2"  # the simulated noise
        # "evidence" in the dropdown: the four run, the best one's snapshots are played
        import core.mass.estimate as estimate
        import viz_app.tabs.mass.runner as runner

        runs: list[str] = []
        for module in (estimate, runner):
            def counted(*args, real=module.run_mass_filter, **kw):
                runs.append(args[1].noise.name)
                return real(*args, **kw)
            monkeypatch.setattr(module, "run_mass_filter", counted)
        s.mass.controls.noise.value = "evidence"
        wait_for(lambda: finished(s) and s.noise_tools.evidence is not None, timeout=90)
        assert s.mass.runner.params.noise.name == "n2"
        assert runs == ["n1", "n2", "n3", "n4"]  # four filters, not five
        assert len(s.mass.runner.snapshots) == len(s.mass.runner.run.segment.observations)
        s.learn.controls.stage.value = CONSISTENCY_STAGE
        text = s.learn.controls.text.content
        assert "The data favour **n2**" in text and "<math" in text


def test_compare_tab_pins_a_and_follows_b(climb_app) -> None:
    with tab(climb_app) as s:
        wait_for(lambda: finished(s), timeout=60)
        cmp = s.noise_tools.compare
        click(cmp.pin)
        assert cmp.a is not None and cmp.a.wind is s.wind.estimate
        a_wind = s.wind.estimate
        s.wind.controls.r_alt.value = 5.0  # B: another R_alt ...
        s.mass.controls.seed.value = 7  # ... and seed, which the comparison overrides with A's
        s.mass.controls.noise.value = "n4"  # ... and noise model
        assert cmp.b.wind is s.wind.estimate and cmp.b.wind is not a_wind
        wait_for(lambda: cmp.wait(1) and cmp.b.mass is not None
                 and cmp.b.mass.noise_model == "n4", timeout=90)
        assert cmp.a.mass.noise_model == "n3" and cmp.b.mass.seed == 0  # A's seed
        text = cmp.table.content
        assert f"{a_wind.log_likelihood:,.1f}" in text
        assert f"{s.wind.estimate.log_likelihood:,.1f}" in text
        assert "R_alt 5" in text and "seed 0 (A's)" in text
        assert [x["label"] for x in cmp.mass.series][1::3] == ["A", "B"]
        assert {tr.name for tr in cmp.profiles.figure.data if tr.name} == {"A ±2σ", "B ±2σ"}
        click(cmp.clear)
        assert cmp.a is None


def test_compare_runs_on_the_type_and_target_the_mass_tab_chose(climb_file: Path,
                                                                 tmp_path: Path) -> None:
    # a file without type codes: the user picks the type in the Mass tab; Compare follows it
    untyped = tmp_path / "untyped.csv"
    frame = pd.read_csv(climb_file)
    frame.drop(columns="typecode").to_csv(untyped, index=False)
    app = build_app(args_for(untyped, particles=1000))
    try:
        with tab(app) as s:
            assert not s.mass.available
            s.mass.choice.aircraft.value = "A320"
            wait_for(lambda: finished(s), timeout=90)
            cmp = s.noise_tools.compare
            click(cmp.pin)
            wait_for(lambda: cmp.wait(1) and (cmp.a.mass is not None or cmp.a.mass_error),
                     timeout=90)
            assert cmp.a.mass_error == ""
            assert cmp.a.mass.mass_kg == pytest.approx(s.mass.runner.snapshots[-1].mass_mean_kg)
            assert "(A320)" in cmp.table.content
    finally:
        app.stop()


def _schiphol_head(tmp_path: Path, seconds: float) -> Path:
    import pandas as pd

    from tests.conftest import SCHIPHOL

    df = pd.read_csv(SCHIPHOL)
    path = tmp_path / f"schiphol_{seconds:.0f}s.csv"
    df[df.timestamp < df.timestamp.min() + seconds].to_csv(path, index=False)
    return path


def test_tune_from_data_moves_the_sliders_to_the_fit(tmp_path: Path) -> None:
    from core.wind import checked_tuning

    with after_tuning(_schiphol_head(tmp_path, 600.0), 120) as (app, s, start):
        nt = s.noise_tools
        oracle = checked_tuning(app.data.flight, start, app.data.own, nt.observations)
        # these ten minutes of Mode-S winds: the leave-aircraft-out fit predicts the
        # aircraft left out of the profile better
        assert oracle.ok and oracle.check is not None and oracle.check.better
        assert nt.tune_result.settings == oracle.settings
        assert s.wind.settings.r_alt == oracle.settings.r_alt == s.wind.controls.r_alt.value
        c = s.wind.controls
        assert c.alpha.value == oracle.settings.alpha and c.q.value == oracle.settings.q
        assert c.q.max >= c.q.value and c.alpha.step <= c.alpha.value  # it shows
        assert s.wind.estimate.log_likelihood == pytest.approx(oracle.log_likelihood, rel=1e-9)
        assert nt.wind_panel.surface.visible and "Tuned:" in nt.wind_panel.tune_status.content
        assert "left out of the profile" in nt.wind_panel.tune_status.content
        assert "objective: held-out" in nt.wind_panel.tune_status.content
        # the NIS plot's x range is the data's minutes (uPlot's own ran to 8e7 after a fit)
        x_min = nt.wind_panel.nis.data[0]
        assert nt.wind_panel.nis.scales["x"]["range"] == (0.0, float(x_min[-1])) != (0, 0)
        assert "fit" in {t.name for t in nt.wind_panel.surface.figure.data}
        assert not nt.wind_panel.tune.disabled


@pytest.mark.slow
def test_a_fit_that_predicts_worse_is_shown_and_not_applied() -> None:
    """sample.csv: the likelihood's fit predicts the aircraft left out of the profile worse
    than the defaults for its reported winds (2.70 against 2.39 m/s): the sliders stay, the
    tab says why and what the fit was."""
    from tests.conftest import SAMPLES

    with after_tuning(SAMPLES / "sample.csv", 180, particles=1000) as (_, s, start):
        nt = s.noise_tools
        result = nt.tune_result
        assert result is not None and result.check is not None
        assert not result.ok and result.check.tuned > result.check.given
        assert s.wind.settings == start and s.wind.controls.r_alt.value == start.r_alt
        status = nt.wind_panel.tune_status.content
        assert status.startswith("**Not tuned:** the fit predicts aircraft left out")
        fitted = result.check.fitted["r_alt"]
        assert fitted != start.r_alt
        assert f"The fit, not applied: r_alt {fitted:.4g} (m/s)²" in status
        assert "left out of the profile" in status and "\n" not in status


def test_too_few_reports_to_tune_keep_the_settings(tmp_path: Path) -> None:
    with after_tuning(_schiphol_head(tmp_path, 20.0), 60) as (_, s, start):
        status = s.noise_tools.wind_panel.tune_status.content
        assert status.startswith("**Not tuned:** too few reports") and "\n" not in status
        assert s.wind.settings == start
