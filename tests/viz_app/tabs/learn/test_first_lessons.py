"""The gentler start of the Learn tab, checked against hand-worked numbers and the core: the
scalar Kalman filter on one bin, two bins and C, P as a heat map and the negative gains it
explains, the jump to the largest |K e|, and the cloud before and after resampling."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from core import load_flight
from core.wind import WindEstimate, WindSettings, estimate_wind
from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, click, tab, wait_for
from viz_app.server.serve import App, build_app
from viz_app.tabs.learn.lessons import wind_lesson
from viz_app.tabs.learn.lessons.first_steps import (
    LessonNumbers,
    largest_update_second,
    negative_gains,
    scalar_steps,
    two_bin_snapshots,
)
from viz_app.tabs.learn.lessons.first_text import covariance_numbers
from viz_app.tabs.learn.lessons.wind import COVARIANCE, ONE_BIN, TWO_BINS
from viz_app.tabs.learn.plots import covariance_figure, scalar_figure


def test_scalar_filter_by_hand() -> None:
    # P0 = 25, Q = 1, R = 4, x0 = 8, y = 12, worked with fractions:
    # second 1: P⁻ = 26, K = 26/30 = 13/15, x = 8 + 13/15·4 = 172/15, P = (2/15)·26 = 52/15
    # second 2: P⁻ = 67/15, K = (67/15)/(67/15 + 4) = 67/127, e = 12 − 172/15 = 8/15
    a, b = scalar_steps(LessonNumbers(p0=25.0, q=1.0, r=4.0, report=12.0, x0=8.0))[:2]
    assert (a.p_prior, a.gain, a.innovation) == pytest.approx((26.0, 13 / 15, 4.0))
    assert (a.x, a.p) == pytest.approx((172 / 15, 52 / 15))
    assert (b.p_prior, b.gain, b.innovation) == pytest.approx((67 / 15, 67 / 127, 8 / 15))
    assert b.x == pytest.approx(172 / 15 + 67 / 127 * 8 / 15)
    assert b.p == pytest.approx((1 - 67 / 127) * 67 / 15)
    text = wind_lesson(None, None, ONE_BIN, numbers=LessonNumbers())
    for shown in ("0.8667", "11.47 m/s", "P = (1 − 0.8667)·26 = 3.467", "K = 0.5276"):
        assert shown in text


def test_scalar_gain_follows_r_and_the_band_narrows() -> None:
    low, high = (scalar_steps(LessonNumbers(r=r)) for r in (4.0, 16.0))
    assert high[0].gain == pytest.approx(26 / 42)  # K = P⁻/(P⁻ + R)
    assert high[0].gain < low[0].gain
    for s in low:  # the update always narrows what the predict widened
        assert s.p < s.p_prior
    fig = scalar_figure(low, 12.0, 25.0)
    band = np.asarray(fig.data[0].y, dtype=float)
    n = len(band) // 2
    width = band[::-1][:n] - band[:n]  # upper minus lower, point by point
    assert width[0] == pytest.approx(4 * 5.0)  # ±2σ with σ = √25 before the first predict
    assert width[2] == pytest.approx(4 * np.sqrt(low[0].p))


def test_two_bins_c_and_the_negative_gain() -> None:
    first, second = two_bin_snapshots(LessonNumbers(report_alt_ft=200.0))
    np.testing.assert_allclose(first.C[0], [0.6, 0.4])  # eq. 7's 1700 ft between 1500/2000
    s = 26.0 * (0.36 + 0.16) + 4.0  # C P⁻ Cᵀ + R with P⁻ = 26 I
    assert first.S[0, 0] == pytest.approx(s)
    np.testing.assert_allclose(first.K[:, 0], [26 * 0.6 / s, 26 * 0.4 / s])
    assert first.P[0, 1] == pytest.approx(-26.0 ** 2 * 0.24 / s)  # eq. 16: negative
    # the next report on the 0 ft bin: K = P⁻[:, 0] / (P⁻[0, 0] + R), negative on 500 ft
    p = first.P + np.eye(2)
    np.testing.assert_allclose(second.K[:, 0], p[:, 0] / (p[0, 0] + 4.0))
    assert second.K[1, 0] < 0
    text = wind_lesson(None, None, TWO_BINS, numbers=LessonNumbers())
    assert "C = [0.6, 0.4]" in text and "negative gain" in text


@pytest.fixture(scope="module")
def sample_est() -> WindEstimate:
    return estimate_wind(load_flight(SAMPLES / "sample.csv"), WindSettings())


def test_jump_lands_on_the_largest_k_e(sample_est: WindEstimate) -> None:
    run = sample_est.runs["speed"]
    moves = {int(k): float(np.abs(run.snapshot(int(k)).K @ run.snapshot(int(k)).e).max())
             for k in run.k_steps}
    best = max(moves, key=moves.__getitem__)
    assert largest_update_second(run) == best
    assert moves[best] > 2 * np.median(list(moves.values()))  # a visible update indeed


def test_negative_gain_claims_hold_where_stated(sample_est: WindEstimate) -> None:
    run = sample_est.runs["speed"]
    seen = 0
    for k in run.k_steps[::7]:
        snap = run.snapshot(int(k))
        text = covariance_numbers(snap, sample_est)
        gains = negative_gains(snap)
        if not gains:
            assert "no bin outside a report's two bins gets a negative gain" in text
            continue
        g = gains[0]
        assert snap.K[g.bin, g.report] < 0 and snap.C[g.report, g.bin] == 0
        if len(snap.y) == 1:  # K = P⁻ Cᵀ / S: the sign the text explains
            seen += 1
            assert g.gain == pytest.approx(g.pct / snap.S[0, 0])
            assert g.pct < 0 and "negatively correlated" in text
    assert seen > 5


def test_heat_map_is_the_cores_p(sample_est: WindEstimate) -> None:
    snap = sample_est.runs["speed"].snapshot(600)
    fig = covariance_figure(snap.P, sample_est.bins.altitude_ft, "P")
    np.testing.assert_array_equal(np.asarray(fig.data[0].z, dtype=float), snap.P)
    off = snap.P - np.diag(np.diag(snap.P))
    assert fig.data[0].zmin == -np.abs(off).max() and fig.data[0].zmid == 0.0


# --- in a session ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sample_app() -> Iterator[App]:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    yield app
    app.stop()


def test_learn_tab_starts_gently_and_selects_by_name(sample_app: App) -> None:
    with tab(sample_app) as s:
        learn, w = s.learn, s.learn.widgets
        assert learn.stages[:3] == [f"wind: {ONE_BIN}", f"wind: {TWO_BINS}",
                                    "wind: power-law start"]
        assert learn.controls.stage.value == f"wind: {ONE_BIN}"  # the gentle start is first
        learn.show()
        assert w.plot.visible and w.sliders["r"].visible
        assert not w.sliders["report_alt_ft"].visible and not w.jump.visible
        # the widgets lie between the stage dropdown and its text (the plot high in the tab)
        c = learn.controls
        assert c.stage.order < w.folder.order < w.plot.order < c.text.order
        w.sliders["r"].value = 16.0  # runs the callback as a browser change would
        text = learn.controls.text.content  # K = 26/(26 + 16) = 0.619
        assert "<mn>0.619</mn>" in text and "8 + 0.619·(12 − 8)" in text
        learn.select(TWO_BINS)
        assert w.sliders["report_alt_ft"].visible and "C = [0.6, 0.4]" in \
            learn.controls.text.content
        learn.select("wind: building C")
        assert learn.controls.stage.value == "wind: building C" and w.jump.visible
        assert not w.plot.visible
        with pytest.raises(ValueError, match="no single stage"):
            learn.select("gain")
        w.sliders["r"].value = float("nan")  # a forged value: refused, the tab lives on
        learn.select(ONE_BIN)
        assert "R (m/s)² must be a number" in learn.controls.text.content
        w.sliders["r"].value = 4.0
        learn.show()
        assert "0.8667" in learn.controls.text.content


def test_heat_map_and_jump_in_a_session(sample_app: App) -> None:
    with tab(sample_app) as s:
        if s.playback.playing:
            s.playback.toggle()
        s.learn.select(COVARIANCE)
        k = s.learn.jump_second()
        click(s.learn.widgets.jump)  # as the browser presses it
        est = s.wind.estimate
        assert k == largest_update_second(est.runs["speed"])
        assert round(s.now - est.t0) == k  # the time moved there
        snap = s.wind.snapshot(s.now)
        assert snap.k == k
        fig = s.learn.widgets.plot.figure
        np.testing.assert_array_equal(np.asarray(fig.data[0].z, dtype=float), snap.P)
        assert "Most negative off-diagonal" in s.learn.controls.text.content


def test_cloud_before_and_after_resampling_in_a_session(sample_app: App) -> None:
    with tab(sample_app) as s:
        wait_for(lambda: s.mass.runner.done, timeout=120)
        if s.playback.playing:
            s.playback.toggle()
        seg = s.mass.runner.target_segment()
        assert seg is not None
        s.playback.seek((seg[0] + seg[1]) / 2 - sample_app.data.t_start)  # a weighed step
        s.learn.select("mass: resample")
        w = s.learn.widgets
        assert w.plot.visible
        fig = w.plot.figure
        snap = s.mass.snapshot_shown()
        assert snap.extra["resampled"]
        np.testing.assert_array_equal(np.asarray(fig.data[0].x, dtype=float),
                                      np.asarray(snap.particles.mass_kg, dtype=float))
        # N = 1000 particles are all shown: the after cloud is the core's own ancestors
        after = np.sort(np.asarray(snap.particles.mass_kg, dtype=float)[
            np.unique(np.searchsorted(np.asarray(snap.display_index), snap.ancestors))])
        np.testing.assert_allclose(np.sort(np.asarray(fig.data[1].x, dtype=float)), after)
        text = s.learn.controls.text.content
        assert "Resampling every step" in text
        assert s.learn.stages.index("mass: kernel") < s.learn.stages.index("mass: weight")


def test_a_wrong_first_lesson_claim_fails() -> None:
    from viz_app.tabs.learn.lessons.claims import observed_effect
    from viz_app.tabs.learn.lessons.question_files import QUESTIONS_DIR, parse_question

    text = (QUESTIONS_DIR / "wind-08-two-bins-neighbour.md").read_text(encoding="utf-8")
    moved = parse_question(text.replace("values: 200", "values: 0"), "moved.md")
    assert observed_effect(moved) == "zero" != moved.claimed_effect  # no correlation, no sign
    r = (QUESTIONS_DIR / "wind-06-one-bin-r.md").read_text(encoding="utf-8")
    swapped = parse_question(r.replace("values: 4, 16", "values: 16, 4"), "swapped.md")
    assert observed_effect(swapped) == "rises" != swapped.claimed_effect


@pytest.fixture(scope="module")
def climb_snapshots(tmp_path_factory: pytest.TempPathFactory) -> list:
    import dataclasses

    from core.mass import (
        FilterParams,
        MassSettings,
        climb_segment,
        noise_model,
        performance,
        run_mass_filter,
        simulate_climb,
    )

    path = tmp_path_factory.mktemp("climb") / "climb.csv"
    simulate_climb("B737", 60_000.0, 0.96, duration_s=40, seed=5).to_csv(path, index=False)
    flight = load_flight(path)
    seg = climb_segment(flight, flight.aircraft[0])
    s = dataclasses.replace(MassSettings(), particles=1000, display_max=200)
    params = FilterParams.from_settings(s, performance("B737"), noise_model("n2"))
    return [list(run_mass_filter(seg.observations, params, 0)), params]


def test_ridge_shift_lies_on_the_cores_ridge(climb_snapshots: list) -> None:
    from core.mass import ridge_of_cloud
    from viz_app.tabs.learn.lessons.resampling import ridge_shift_kg

    snaps, _ = climb_snapshots
    snap = snaps[-1]
    lo, hi = ridge_shift_kg(snap, 0.1)  # type: ignore[misc]
    lw = np.asarray(snap.log_weights)
    m, eta = ridge_of_cloud(snap.particles, np.exp(lw - lw.max()), snap.extra["perf"],
                            snap.extra["conditions"], n=200)
    assert np.interp([lo, hi], m, eta) == pytest.approx(
        [snap.eta_mean * 0.9, snap.eta_mean * 1.1], rel=1e-3)
    assert lo < snap.mass_mean_kg < hi


def test_cloud_after_resampling_of_a_subsample(climb_snapshots: list) -> None:
    from viz_app.tabs.learn.lessons.resampling import cloud_pair

    snaps, params = climb_snapshots
    first = cloud_pair(snaps[0], params)
    assert first.how == "initial" and first.copies.sum() == len(snaps[0].particles)
    pair = cloud_pair(snaps[-1], params)  # 200 of 1000 shown: most ancestors are not
    assert pair.how == "subsample" and "shown ones resampled" in pair.after_title
    assert pair.copies.sum() == len(snaps[-1].particles)  # every slot filled once
    heavy = np.argsort(-pair.weight)[:5]  # the heaviest shown particles survive
    kept = set(zip(pair.after_mass_kg.tolist(), pair.after_eta.tolist(), strict=True))
    assert all((pair.mass_kg[i], pair.eta[i]) in kept for i in heavy)
