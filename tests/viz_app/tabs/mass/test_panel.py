"""MassPanel against a real (headless) viser server: the plot data it sets."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest

from core.mass import DEPLETION, collapse_of
from tests.viz_app.mass_fakes import fake_mass_snapshot
from viz_app.tabs.mass.panel import CLOUD_CAP, SCENE_CAP, SCENE_NAME, MassPanel, stride_subsample


@pytest.fixture(scope="module")
def real_snapshots():
    """A real particle-filter run (2,000 particles) on a simulated B737 climb."""
    from core.flight import load_flight
    from core.mass.filter import FilterParams, run_mass_filter
    from core.mass.noise import noise_model
    from core.mass.performance import performance
    from core.mass.segment import climb_segment
    from core.mass.simulate import simulate_climb

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "climb.csv"
        simulate_climb("B737", 60_000.0, 0.96, duration_s=40, seed=2).to_csv(path, index=False)
        flight = load_flight(path)
    seg = climb_segment(flight, flight.aircraft[0])
    params = FilterParams(perf=performance("B737"), noise=noise_model("n2"), particles=2000,
                          display_max=2000)
    return list(run_mass_filter(seg.observations, params, seed=5))


def test_show_sets_the_snapshots_means(server, real_snapshots) -> None:
    panel = MassPanel(server.gui, server.scene)
    upto = 25
    panel.show(real_snapshots, upto, {"mass_kg": 60_000.0, "eta": 0.96})
    used = real_snapshots[: upto + 1]
    t, mean, lo, hi, mn, mx, truth = panel.mass_plot.data
    np.testing.assert_allclose(mean, [s.mass_mean_kg for s in used])
    np.testing.assert_allclose(hi - lo, [4 * s.mass_std_kg for s in used])  # ±2σ band
    np.testing.assert_allclose(t, [s.t - real_snapshots[0].t for s in used])
    np.testing.assert_allclose(truth, 60_000.0)
    assert np.all(mn <= mx)
    assert panel.mass_plot.series[6]["show"] is True
    np.testing.assert_allclose(panel.eta_plot.data[1], [s.eta_mean for s in used])
    np.testing.assert_allclose(panel.ess_plot.data[1], [s.ess for s in used])
    # Σ 1/ESS so far, and its threshold, as core.mass.collapse counts them
    d = panel.ess_plot.data[3]
    assert d[-1] == pytest.approx(collapse_of([s.ess for s in used], used[0].n).depletion)
    assert np.all(np.diff(d) > 0) and np.all(panel.ess_plot.data[4] == DEPLETION)
    panel.set_span(40.0)  # the time axis follows the segment; the right axis stays
    assert set(panel.ess_plot.scales) == {"x", "D"} and panel.ess_plot.scales["x"]["max"] == 40.0
    assert real_snapshots[upto].mass_mean_kg != real_snapshots[0].mass_mean_kg
    # the cloud plot draws the step's particles, coloured by weight (max weight = 1)
    scatter = next(tr for tr in panel.cloud_plot.figure.data if tr.type == "scattergl")
    np.testing.assert_allclose(scatter.x, real_snapshots[upto].particles.mass_kg, rtol=1e-6)
    assert max(scatter.marker.color) == pytest.approx(1.0)


def test_unknown_truth_hides_the_truth_series(server, real_snapshots) -> None:
    panel = MassPanel(server.gui, server.scene)
    panel.show(real_snapshots, 10, None)
    assert panel.mass_plot.series[6]["show"] is False
    assert len(panel.mass_plot.data) == 7
    assert all(len(a) == 11 for a in panel.mass_plot.data)
    names = [tr.name for tr in panel.cloud_plot.figure.data]
    assert len(names) == 2 and names[1] == "m–η ridge"  # no truth marker; the ridge drawn
    ridge = panel.cloud_plot.figure.data[1]
    snap = real_snapshots[10]
    # the ridge passes through the cloud's weighted mean (every point climbs alike)
    w = np.exp(snap.log_weights - snap.log_weights.max())
    m_mean = float(np.dot(w, snap.particles.mass_kg) / w.sum())
    e_mean = float(np.dot(w, snap.particles.eta) / w.sum())
    assert np.interp(m_mean, ridge.x, ridge.y) == pytest.approx(e_mean, abs=0.01)
    assert np.all(np.diff(ridge.y) > 0)  # heavier needs more thrust
    panel.show(real_snapshots, 10_000, None)  # clipped to the last step
    assert len(panel.mass_plot.data[0]) == len(real_snapshots)


def test_large_clouds_are_subsampled_to_the_cap(server) -> None:
    rng = np.random.default_rng(7)
    snaps = [fake_mass_snapshot(False, rng, n_shown=20_000) for _ in range(3)]
    panel = MassPanel(server.gui, server.scene, scene_units_per_m=0.001)
    panel.show(snaps, 2, None)
    types = [tr.type for tr in panel.cloud_plot.figure.data]
    assert types == ["heatmap", "scattergl"]  # a density under the subsample
    scatter = panel.cloud_plot.figure.data[1]
    keep = stride_subsample(20_000, CLOUD_CAP)
    assert len(scatter.x) == len(keep) <= CLOUD_CAP
    np.testing.assert_allclose(scatter.x, snaps[2].particles.mass_kg[keep], rtol=1e-6)
    heat = np.asarray(panel.cloud_plot.figure.data[0].z)
    w = np.exp(snaps[2].log_weights - snaps[2].log_weights.max())
    assert heat.sum() == pytest.approx(w.sum(), rel=1e-6)  # the density holds all the weight
    cloud = server.scene.get_handle_by_name(SCENE_NAME)
    assert cloud is not None and len(cloud.points) == len(stride_subsample(20_000, SCENE_CAP))
    np.testing.assert_allclose(cloud.points[:, 2], 0.001 * snaps[2].particles.z_m[::2],
                               rtol=1e-5)


def test_progress_and_missing_data(server) -> None:
    panel = MassPanel(server.gui, server.scene)
    panel.progress(30, 120)
    assert panel.progress_bar.visible and panel.progress_bar.value == pytest.approx(25.0)
    assert "30 of 120" in panel.status.content
    panel.progress(120, 120)
    assert not panel.progress_bar.visible
    panel.show([], 0, None)
    assert "not available" in panel.status.content


def test_segment_posterior_is_drawn_only_when_ticked(server, real_snapshots) -> None:
    """The ridge and the mean ±2σ of a segment posterior, in the cloud, when the box is ticked;
    the subtitle says why there is none yet."""
    from core.mass.segment_posterior import SegmentPosterior

    masses = np.array([55_000.0, 60_000.0, 65_000.0])
    eta = np.array([[0.90, 0.91], [0.95, 0.96], [1.00, 1.01]])
    ll = np.array([[0.0, -1.0], [-5.0, 0.0], [0.0, -9.0]])
    weights = np.array([[0.1, 0.0], [0.1, 0.6], [0.2, 0.0]])
    post = SegmentPosterior(masses, eta, ll, np.ones_like(eta), weights)
    panel = MassPanel(server.gui, server.scene)
    panel.set_posterior(post)
    panel.show(real_snapshots, 10, None)
    names = [tr.name for tr in panel.cloud_plot.figure.data]
    assert "segment posterior" not in names
    panel.show_posterior.value = True
    panel.show(real_snapshots, 10, None)
    fig = panel.cloud_plot.figure
    mark = next(tr for tr in fig.data if tr.name == "segment posterior")
    assert mark.x[0] == pytest.approx(post.mass_kg) and mark.y[0] == pytest.approx(post.eta_mean)
    band = next(tr for tr in fig.data if tr.name == "segment posterior ±2σ")
    assert all(abs(m - post.mass_kg) <= 2 * post.mass_std_kg for m in band.x)
    assert len(band.x) >= 1
    ridge = next(tr for tr in fig.data if tr.name == "segment's ridge")
    np.testing.assert_allclose(ridge.y, [0.90, 0.96, 1.00])  # the most likely η of each mass
    assert f"{post.mass_kg:,.0f}" in fig.layout.title.text
    panel.set_posterior(None, "computing the segment posterior…")
    panel.show(real_snapshots, 10, None)
    assert "computing" in panel.cloud_plot.figure.layout.title.text
