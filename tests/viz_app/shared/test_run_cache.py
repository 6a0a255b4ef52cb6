"""Tabs on the same file and settings share their runs: the wind filter runs once for many tabs,
a particle-filter run is computed once and followed by every tab that asks for it, and the
cache stays within its bounds."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from core.wind import WindSettings
from tests.viz_app.conftest import args_for, connect, wait_for
from tests.viz_app.shared.conftest import ask_at_once
from viz_app.server.serve import App, build_app
from viz_app.session.session import Session
from viz_app.shared.run_cache import RunCache, SharedMassRun


def test_tabs_share_wind_and_mass_runs(climb_file: Path) -> None:
    app = build_app(args_for(climb_file, aircraft="A320", particles=1000))
    cache = app.data.cache
    try:
        (c1, s1), (c2, s2) = connect(app), connect(app)
        try:
            assert cache.wind_runs == 1 and s1.wind.estimate is s2.wind.estimate
            wait_for(lambda: s1.mass.runner.done and s2.mass.runner.done)
            assert cache.mass_runs == 1  # one computed, the other followed it
            assert s1.mass.runner.snapshots == s2.mass.runner.snapshots
            assert s1.mass.runner.snapshots[-1] is s2.mass.runner.snapshots[-1]
            s2.wind.controls.alpha.value = 2.0  # another setting: its own run...
            assert cache.wind_runs == 2 and s1.wind.settings.alpha != 2.0
            s1.wind.controls.alpha.value = 2.0  # ...which the first tab then shares
            assert cache.wind_runs == 2 and s1.wind.estimate is s2.wind.estimate
            s2.mass.controls.seed.value = 3
            wait_for(lambda: s2.mass.runner.done)
            assert cache.mass_runs >= 2
            assert [x.mass_mean_kg for x in s2.mass.runner.snapshots] != [
                x.mass_mean_kg for x in s1.mass.runner.snapshots]
        finally:
            c1.close()
            c2.close()
    finally:
        app.stop()


def test_wind_computed_once_for_concurrent_asks() -> None:
    cache = RunCache()
    calls, out = ask_at_once(lambda compute: cache.wind(WindSettings(), compute))
    assert calls == 1 and len({id(o) for o in out}) == 1


def test_cache_bounds() -> None:
    cache = RunCache(wind_entries=2, mass_bytes=1000)
    for a in (0.1, 0.2, 0.3):
        cache.wind(WindSettings(alpha=a), object)
    assert cache.wind_runs == 3
    cache.wind(WindSettings(alpha=0.1), object)  # the oldest went: computed again
    assert cache.wind_runs == 4
    runs = []
    for k in range(3):
        run, new = cache.mass(k)
        assert new
        run.nbytes = 600  # as if filled
        runs.append(run)
    assert cache.mass_nbytes <= 1200  # over the budget only by the newest entry
    run, new = cache.mass(0)
    assert new  # evicted, so computed again


def test_a_run_nobody_follows_stops() -> None:
    cache = RunCache()
    run, new = cache.mass("k")
    assert new and run.followers == 1
    follower, again = cache.mass("k")
    assert follower is run and not again and run.followers == 2
    cache.leave(run)
    cache.leave(run)
    assert run.followers == 0
    assert isinstance(run, SharedMassRun)


@contextmanager
def two_tabs_run(path: Path) -> Iterator[tuple[App, Session, Session]]:
    """An app on ``path`` (A320, 1,000 particles) and two tabs whose runs are done."""
    app = build_app(args_for(path, aircraft="A320", particles=1000))
    try:
        (c1, s1), (c2, s2) = connect(app), connect(app)
        try:
            wait_for(lambda: s1.mass.runner.done and s2.mass.runner.done)
            yield app, s1, s2
        finally:
            c1.close()
            c2.close()
    finally:
        app.stop()


def test_whole_climb_ridges_once_for_two_tabs(climb_file: Path) -> None:
    """Ticking the whole climb's ridges computes the climb's posterior once the run is done,
    once for both tabs, equal to core.mass.climb_posterior with the run's settings and wind;
    the figure has a line per piece, the ±2σ bar, and is hidden again when unticked."""
    from core.mass import climb_posterior
    from core.wind import estimate_wind

    with two_tabs_run(climb_file) as (app, s1, s2):
        cache = app.data.cache
        assert s1.mass.runner.climb is None and cache.climb_runs == 0
        assert not s1.mass.climb.plot.visible
        s1.mass.climb.show_climb.value = True
        wait_for(lambda: s1.mass.runner.climb is not None, 120)
        s2.mass.climb.show_climb.value = True
        wait_for(lambda: s2.mass.runner.climb is not None, 60)
        assert cache.climb_runs == 1 and s2.mass.runner.climb is s1.mass.runner.climb
        post = s1.mass.runner.climb
        run = s1.mass.runner.run
        ref = climb_posterior(app.data.flight, run.settings, target=s1.mass.runner.target,
                              aircraft="A320",
                              wind_profile=estimate_wind(app.data.flight, WindSettings()))
        assert post.mass_kg == pytest.approx(ref.mass_kg)
        wait_for(lambda: s1.mass.climb.drawn is not None
                 and s1.mass.climb.drawn[0] == id(post))
        fig = s1.mass.climb.plot.figure
        names = [t.name for t in fig.data]
        assert sum(n.endswith(" ft") for n in names) == len(post.pieces)
        assert "whole climb ±2σ" in names and "truth" in names  # a simulated file
        assert s1.mass.climb.plot.visible
        s1.mass.climb.show_climb.value = False
        wait_for(lambda: not s1.mass.climb.plot.visible)


def test_segment_posterior_on_demand_once_for_two_tabs(climb_file: Path) -> None:
    """Ticking the segment posterior computes it once the run is done, once for both tabs, and
    its mean is the one core.mass.segment_posterior gives on the same run."""
    from core.mass.segment_posterior import segment_posterior

    with two_tabs_run(climb_file) as (app, s1, s2):
        cache = app.data.cache
        assert s1.mass.runner.posterior is None and cache.posterior_runs == 0
        s1.mass.panel.show_posterior.value = True
        wait_for(lambda: s1.mass.runner.posterior is not None, 60)
        s2.mass.panel.show_posterior.value = True
        wait_for(lambda: s2.mass.runner.posterior is not None, 60)
        assert cache.posterior_runs == 1
        assert s2.mass.runner.posterior is s1.mass.runner.posterior
        run = s1.mass.runner.run
        ref = segment_posterior(run.segment.observations, run.params)
        assert s1.mass.runner.posterior.mass_kg == pytest.approx(ref.mass_kg)
        title = s1.mass.panel.cloud_plot.figure.layout.title.text
        assert "segment posterior" in title
