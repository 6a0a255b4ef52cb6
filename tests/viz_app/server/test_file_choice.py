"""Choices in a real viser server with websocket clients: a tab switches its file (dropdown and
upload) or its own track without disturbing the other tabs, and a click on an aircraft in the
scene makes it the mass target. The oracle for the wind runs is the core run on its own."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import numpy as np
import pytest
from viser import UploadedFile

from core.wind import WindSettings, airborne, estimate_wind
from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, connect, wait_for
from tests.viz_app.fake_client import FakeClient
from viz_app.scene.geometry import to_scene
from viz_app.server.file_choice import FileChoice
from viz_app.server.serve import App, build_app
from viz_app.session.session import Session

CLIMB = "climb_BAW3AK_LFBO.csv"


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    a = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    yield a
    a.stop()


def choice_of(app: App, s: Session) -> FileChoice:
    return app.choices[s.client.client_id]


def current(app: App, s: Session) -> Session:
    return app.sessions[s.client.client_id]


def last_state(est) -> np.ndarray:
    """The speed filter's state at the file's last second."""
    x, _ = est.runs["speed"].states_at(np.array([est.n_steps - 1]))
    return np.asarray(x)


def track_points(s: Session) -> int:
    h = s.client.scene.get_handle_by_name("/tracks/all")
    assert h is not None
    return len(np.asarray(h.points))


def test_a_tab_switches_file_and_the_other_tab_stays(app: App) -> None:
    ca, a = connect(app)
    cb, b = connect(app)
    try:
        assert choice_of(app, a).file.value == "sample.csv"
        assert CLIMB in choice_of(app, a).file.options
        points_before = track_points(a)
        choice_of(app, a).file.value = CLIMB  # as the browser's dropdown would
        new = current(app, a)
        assert new is not a and new.app.flight.path.name == CLIMB
        assert a.playback.closed.is_set()  # the old session stopped
        # the new scene and panels are the new file's
        assert track_points(new) != points_before
        ref = estimate_wind(new.app.flight, WindSettings(), new.app.own)
        assert new.wind.estimate is not None
        np.testing.assert_allclose(last_state(new.wind.estimate), last_state(ref), rtol=1e-9)
        assert new.wind.panel.span_min == pytest.approx(new.app.duration_s / 60.0)
        assert choice_of(app, new).file.value == CLIMB
        # the other tab: same session, same file, still drawing
        assert current(app, b) is b and b.app.flight.path.name == "sample.csv"
        r = b.redraws
        b.playback.seek(b.playback.time_s + 10)
        assert b.redraws > r and not b.playback.closed.is_set()
        # a third tab on the climb shares the first's data and its runs
        cc, c = connect(app)
        try:
            runs = new.app.cache.wind_runs
            choice_of(app, c).file.value = CLIMB
            third = current(app, c)
            assert third.app is new.app and new.app.cache.wind_runs == runs
        finally:
            cc.close()
    finally:
        ca.close()
        cb.close()


def test_a_bad_upload_leaves_the_tab_on_its_file(app: App) -> None:
    c, s = connect(app)
    try:
        fc = choice_of(app, s)
        names = fc.file.options
        fc.receive(UploadedFile("../../../etc/evil.csv", b"\x00\xff" * 5000))
        assert current(app, s) is s and s.app.flight.path.name == "sample.csv"
        assert fc.last_notice.startswith("Upload refused: evil.csv: ")
        assert "\n" not in fc.last_notice and "/etc" not in fc.last_notice
        assert not fc.file.disabled and fc.file.options == names
        # a good upload opens in this tab only
        fc.receive(UploadedFile("my climb.csv", (SAMPLES / CLIMB).read_bytes()))
        new = current(app, s)
        assert new is not s and new.app.flight.path.name == "my_climb.csv"
        mine = choice_of(app, new).file.options
        assert any(n.startswith("my_climb.csv") for n in mine)
        c2, other = connect(app)
        try:
            assert not any(n.startswith("my_climb.csv") for n in choice_of(app, other).file.options)
        finally:
            c2.close()
    finally:
        c.close()


def test_a_choice_outside_the_list_is_put_back(app: App) -> None:
    c, s = connect(app)
    try:
        fc = choice_of(app, s)
        fc.file.value = "../../etc/passwd"  # a forged value
        assert current(app, s) is s and fc.file.value == "sample.csv"
        assert "not among" in fc.last_notice
    finally:
        c.close()


def test_own_track_reruns_the_wind_filter_and_keeps_the_time(app: App) -> None:
    c, s = connect(app)
    try:
        fc = choice_of(app, s)
        s.wind.controls.alpha.value = 2.0
        s.playback.seek(900)
        label = next(k for k, v in fc.own_by_label.items() if v not in ("ground",))
        icao = fc.own_by_label[label]
        fc.own.value = label
        new = current(app, s)
        assert new is not s and new.app.own.icao24 == icao
        assert new.app.flight is s.app.flight  # same file, not read again
        assert new.playback.time_s == 900 and new.wind.settings.alpha == 2.0
        ref = estimate_wind(s.app.flight, dataclasses.replace(s.app.wind_defaults, alpha=2.0),
                            airborne(s.app.flight, icao))
        est = new.wind.estimate
        assert est is not None
        np.testing.assert_allclose(last_state(est), last_state(ref), rtol=1e-9)
        assert not np.allclose(last_state(est), last_state(s.wind.estimate))
        assert choice_of(app, new).own.value == label
        own = new.client.scene.get_handle_by_name("/tracks/own/label")
        assert own is not None and icao in own.text
    finally:
        c.close()


def test_clicking_an_aircraft_makes_it_the_mass_target(app: App) -> None:
    c, s = connect(app)
    try:
        t = s.now
        now = s.app.traffic.at(t)
        others = [i for i, icao in enumerate(now.icao24) if icao != s.mass.runner.target]
        assert others, "no other aircraft in the air at the start time"
        k = others[0]
        icao = str(now.icao24[k])
        p = to_scene(now.east_m[k:k + 1], now.north_m[k:k + 1], now.alt_ft[k:k + 1])[0]
        above = p + np.array([0.0, 0.0, 30.0])
        # a ray from above, straight down onto it; one far from every aircraft hits nothing
        assert s.terminal.picked(above, (0, 0, -1)) == icao
        assert s.terminal.picked((500.0, 500.0, 30.0), (0, 0, -1)) is None
        # the browser's instance index wins when it lies on the ray, not otherwise (a frame
        # drawn since the click may have put another aircraft at that index)
        assert s.terminal.picked(above, (0, 0, -1), index=k) == icao
        pos = to_scene(now.east_m, now.north_m, now.alt_ft)
        wrong = int(np.argmax(np.linalg.norm(pos[:, :2] - p[:2], axis=1)))
        assert np.linalg.norm(pos[wrong, :2] - p[:2]) > 5
        assert s.terminal.picked(above, (0, 0, -1), index=wrong) == icao
        gen = s.mass.runner.generation
        assert s.terminal.on_pick is not None
        s.terminal.on_pick(icao)  # what the click callback calls
        assert s.mass.runner.target == icao
        assert s.mass.choice.read()[0] == icao  # the dropdown followed
        assert s.mass.runner.generation > gen
        label = s.client.scene.get_handle_by_name("/tracks/target/label")
        assert label is not None and icao in label.text
        if s.mass.runner.aircraft is None:  # no type in the file: the controls say why
            assert s.mass.controls.noise.disabled
            assert "Aircraft type" in s.mass.controls.status.content
    finally:
        c.close()


def test_a_tab_that_leaves_loses_its_uploads(app: App) -> None:
    c = FakeClient(app.port)
    wait_for(lambda: app.sessions)
    cid = max(app.sessions)
    fc = app.choices[cid]
    fc.receive(UploadedFile("x.csv", (SAMPLES / CLIMB).read_bytes()))
    up = [n for n in app.library.names(cid) if n.startswith("x.csv")]
    assert up
    path = app.library.source(up[0]).path
    assert path.exists()
    c.close()
    wait_for(lambda: cid not in app.sessions)
    wait_for(lambda: not path.exists())


def test_a_picked_target_brings_its_type_or_says_why_it_cannot_run(app: App) -> None:
    c, s = connect(app)
    try:
        assert s.mass.runner.aircraft == "B737"  # 48a737, the sample's target
        s.mass.pick("46c470")  # an A20N with a climb
        assert (s.mass.runner.target, s.mass.runner.aircraft) == ("46c470", "A20N")
        assert s.mass.choice.aircraft.value == "A20N" and s.mass.available
        assert not s.mass.controls.noise.disabled
        gen = s.mass.runner.generation
        s.mass.pick("464e6e")  # an A321 that only descends: nothing to run on
        assert s.mass.runner.aircraft == "A321" and not s.mass.available
        assert s.mass.controls.noise.disabled and s.mass.controls.reset.disabled
        status = s.mass.controls.status.content
        assert "no straight climb" in status and "pick another aircraft" in status
        assert s.mass.runner.generation == gen + 1  # the old run abandoned, none started
        s.mass.pick("4ac389")  # a climbing B739: openap lacks its drag polar
        assert s.mass.runner.aircraft is None and s.mass.choice.aircraft.value == "(pick a type)"
        assert "B739" in s.mass.controls.status.content and s.mass.controls.noise.disabled
        assert "B739" not in s.mass.choice.aircraft.options  # only types the filter can run
        s.mass.pick("4c2ba8")  # a climbing B738: the controls come back and it runs
        assert s.mass.available and not s.mass.controls.noise.disabled
        wait_for(lambda: len(s.mass.runner.snapshots) > 3, timeout=120)
        assert s.mass.runner.params.perf.typecode == "B738"
    finally:
        c.close()


def test_a_tab_whose_new_session_fails_gets_its_file_back(
        app: App, monkeypatch: pytest.MonkeyPatch) -> None:
    import viz_app.server.serve as server

    real = server.Session

    def failing(data, client, srv=None, **kw):
        if data.flight.path.name == CLIMB:
            raise RuntimeError("a session that cannot start")
        return real(data, client, srv, **kw)

    monkeypatch.setattr(server, "Session", failing)
    c, s = connect(app)
    try:
        choice_of(app, s).file.value = CLIMB
        back = current(app, s)
        assert back is not s and back.app is s.app  # rebuilt on the file it showed
        assert choice_of(app, back).file.value == "sample.csv"
        assert back.wind.estimate is not None
    finally:
        c.close()
