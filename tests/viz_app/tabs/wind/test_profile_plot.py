"""The profile plot: its direction turns through north without crossing the plot, and its title
says when the clock is past the wind filter's last second."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, tab
from viz_app.server.serve import build_app
from viz_app.shared.direction_axis import (
    DirectionAxis,
    band_polygons,
    unwrapped_profile,
    with_breaks,
)


def test_a_profile_through_north_is_unwrapped_into_a_window_around_it() -> None:
    d, axis = unwrapped_profile(np.array([340.0, 350.0, 355.0, 5.0, 15.0, 30.0]),
                                np.full(6, 5.0))
    assert np.all(np.abs(np.diff(d)) < 20.0)  # no jump of a turn
    assert np.all((d - 5.0 >= axis.lo) & (d + 5.0 <= axis.lo + 360.0))
    layout = axis.layout()
    assert layout["range"] == [axis.lo, axis.lo + 360.0]
    assert "0" in layout["ticktext"] and all(0 <= int(t) < 360 for t in layout["ticktext"])
    assert np.allclose(np.mod(d, 360.0), [340, 350, 355, 5, 15, 30])
    # a report at 2° is drawn beside the profile's 5°, not a turn away
    assert axis.place(np.array([2.0]))[0] == pytest.approx(d[3] - 3.0)


def test_a_profile_of_more_than_a_turn_is_broken_where_it_leaves_the_window() -> None:
    d, axis = unwrapped_profile(np.array([0.0, 120.0, 240.0, 0.0, 120.0]), np.zeros(5))
    assert np.all((d >= axis.lo) & (d <= axis.lo + 360.0))
    x, y = with_breaks(d, np.arange(5.0))
    steps = np.diff(x)
    assert np.isnan(x).any() and np.all(np.abs(steps[np.isfinite(steps)]) <= 180.0)
    assert np.array_equal(y[np.isfinite(y)], np.arange(5.0))
    # the band: one polygon per stretch of the line, none drawn across the window
    bx, by = band_polygons(d, np.full(5, 10.0), np.arange(5.0))
    assert np.array_equal(np.isnan(bx), np.isnan(by))
    polygons = np.split(bx, np.flatnonzero(np.isnan(bx)))
    assert len(polygons) == np.isnan(x).sum() + 1
    assert all(np.nanmax(np.abs(np.diff(p[np.isfinite(p)]))) <= 180.0 + 20.0
               for p in polygons if np.isfinite(p).sum() > 1)


def test_a_profile_inside_0_to_360_keeps_the_plain_axis() -> None:
    d, axis = unwrapped_profile(np.array([200.0, 230.0, 260.0]), np.full(3, 20.0))
    assert axis == DirectionAxis(0.0) and np.allclose(d, [200, 230, 260])
    assert axis.layout()["tickvals"] == [0.0, 90.0, 180.0, 270.0, 360.0]


@pytest.mark.parametrize("name", ["climb_qar_a320.csv", "climb_fuelflow_a320.csv",
                                  "sample.csv"])
def test_the_wind_tab_draws_no_jump_of_a_turn(name: str) -> None:
    app = build_app(args_for(SAMPLES / name, particles=1000))
    try:
        with tab(app) as s:
            fig = s.wind.panel.profile.figure
            estimate = [tr for tr in fig.data if tr.xaxis == "x2" and tr.mode != "markers"
                        and tr.fill is None and tr.line.color == "#1f77b4"]
            assert len(estimate) == 1
            x = np.asarray(estimate[0].x, dtype=float)
            steps = np.diff(x)
            assert np.all(np.abs(steps[np.isfinite(steps)]) < 180.0)  # gaps, never a crossing
            lo, hi = fig.layout.xaxis2.range
            x = x[np.isfinite(x)]
            assert hi - lo == 360.0 and np.all((x >= lo) & (x <= hi))
            band = next(tr for tr in fig.data if tr.xaxis == "x" and tr.fill == "toself")
            assert np.nanmin(np.asarray(band.x, dtype=float)) >= 0.0  # no speed below 0
    finally:
        app.stop()


def test_the_title_says_when_the_clock_is_past_the_filters_seconds() -> None:
    app = build_app(args_for(SAMPLES / "climb_AFR34ZG_LFPG.csv", particles=1000))
    try:
        with tab(app) as s:
            est = s.wind.estimate
            end = est.t0 + est.n_steps - 1 - s.wind.panel.t_start  # the filter's last second
            s.playback.controls.time_slider.value = round(end) - 30
            assert s.wind.panel.profile.figure.layout.title.text == (
                f"profile at +{round(end) - 30} s")
            s.playback.controls.time_slider.value = round(end) + 60
            assert s.wind.panel.profile.figure.layout.title.text == (
                f"profile at +{round(end)} s: the filter's last second, no reports after it")
    finally:
        app.stop()
