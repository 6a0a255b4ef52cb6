"""The Wind tab against a real viser server: α, Q and the bin width rerun the wind filter once
per user action and redraw the profile, the core run independently with the same settings as
the oracle."""

from __future__ import annotations

import numpy as np

from core.limits import LIMITS
from core.wind.estimate import WindSettings, estimate_wind
from tests.viz_app.conftest import click, profile_tips, tab
from viz_app.scene.terminal import ARROW_NM_PER_MS
from viz_app.server.serve import App


def test_alpha_reruns_wind_filter_and_redraws(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        s.playback.controls.time_slider.value = 1800
        tips0 = profile_tips(s)
        rev0, sigma0 = s.wind.panel.revision, [a.copy() for a in s.wind.panel.sigma.data]
        s.wind.controls.alpha.value = 3.0
        assert s.wind.settings.alpha == 3.0 and s.wind.estimate is not None
        # oracle: the core run on its own with the same settings, at the same second
        ref = estimate_wind(s.app.flight, WindSettings(alpha=3.0), s.app.own)
        k = int(np.floor(s.now - ref.t0))
        p = ref.at_seconds([k])
        tips = profile_tips(s)
        np.testing.assert_allclose(np.hypot(*tips.T), p.speed_ms[0] * ARROW_NM_PER_MS,
                                   rtol=1e-4, atol=1e-5)
        assert not np.allclose(tips, tips0)  # the scene changed
        assert s.wind.panel.revision > rev0  # the profile plot was redrawn
        sigma = s.wind.panel.sigma.data  # √P over time follows the new α
        assert any(not np.allclose(a, b) for a, b in zip(sigma[1:], sigma0[1:], strict=True))
        _, var = ref.runs["speed"].states_at(np.rint(sigma[0] * 60.0).astype(np.int64))
        np.testing.assert_allclose(np.vstack(sigma[1:]).T, np.sqrt(var), rtol=1e-6)


def test_q_and_bin_width_rerun(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        s.wind.controls.q.value = 0.05
        assert s.wind.estimate.settings.q == 0.05
        s.wind.controls.bin_ft.value = "1000"
        assert s.wind.estimate.bins.n == 11 and len(profile_tips(s)) == 11
        assert s.wind.panel.bin.options[1] == "1000"
        s.wind.reset()
        assert s.wind.settings == WindSettings() and s.wind.estimate.bins.n == 21


def test_one_wind_rerun_per_user_action(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        w, c = s.wind, s.wind.controls
        n, r = w.reruns, s.redraws
        c.alpha.value = 2.0  # one slider change: one rerun, one redraw
        assert (w.reruns, s.redraws) == (n + 1, r + 1) and w.settings.alpha == 2.0
        c.q.value, c.r_alt.value, c.bin_ft.value = 0.02, 10.0, "1000"
        assert w.reruns == n + 4
        assert w.settings == WindSettings(alpha=2.0, q=0.02, r_alt=10.0, bin_ft=1000.0)
        r = s.redraws
        click(c.reset)  # four handles back to the defaults: still one rerun
        assert (w.reruns, s.redraws) == (n + 5, r + 1)
        assert w.settings == WindSettings() == w.estimate.settings
        assert (c.alpha.value, c.q.value, c.r_alt.value, c.bin_ft.value) == (
            WindSettings().alpha, WindSettings().q, WindSettings().r_alt, "500")
        c.alpha.value = -1.0  # refused: no rerun, the handle back to the settings
        assert w.reruns == n + 5 and c.alpha.value == WindSettings().alpha


def test_r_alt_over_its_decades_and_a_fitted_alpha_as_it_is(schiphol_app: App) -> None:
    """R_alt's log slider reaches the command line's range and moves the exact box with it;
    a typed R_alt moves the slider; α keeps five decimals (a fitted 0.00084 is not 0.00), Q
    seven (a Q fitted to Mode-S winds, 1.5e-5, is not 0.000)."""
    with tab(schiphol_app) as s:
        w, c = s.wind, s.wind.controls
        c.r_alt_log.value = 3.5  # 10^3.5
        assert w.settings.r_alt == c.r_alt.value == 3160.0 and w.estimate is not None
        assert w.estimate.settings.r_alt == 3160.0
        c.r_alt_log.value = 4.0
        assert w.settings.r_alt == 10000.0 == max(LIMITS["r_alt"].hi, 0)
        c.r_alt.value = 100.0  # typed: accepted, the slider follows
        assert w.settings.r_alt == 100.0 and c.r_alt_log.value == 2.0
        c.r_alt_log.value = -2.0
        assert w.settings.r_alt == 0.01
        c.alpha.value = 0.00084
        assert w.settings.alpha == 0.00084 and c.alpha.step <= 1e-5
        c.q.value = 1.52e-5  # typed: exact in the box, the log slider follows
        assert w.settings.q == 1.52e-5 and c.q.step <= 1e-7 and c.q_log.value == -4.82
        c.q_log.value = -5.0  # dragged: the box follows
        assert w.settings.q == c.q.value == 1e-5
        c.q.value = 0.0  # no drift at all: the box takes it, the slider rests at its end
        assert w.settings.q == 0.0 and c.q_log.value == c.q_log.min == -7.0
        n = w.reruns
        c.r_alt_log.value = 1.0  # one move of the slider: one rerun
        assert w.reruns == n + 1 and w.settings.r_alt == 10.0
