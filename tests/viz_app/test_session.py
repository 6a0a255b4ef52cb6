"""Headless tests of the app's session logic against a real viser server.

Each test connects websocket clients (tests/viz_app/fake_client.py) so that viser builds a real
per-client GUI and scene; setting a handle's ``value`` from Python runs its callbacks
synchronously, as a browser change would. The oracle for the redraws is the wind core run
independently with the same settings.
"""

from __future__ import annotations

import argparse
import json
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from core.errors import FlightDataError
from core.units import NM
from core.wind.estimate import WindSettings, estimate_wind
from tests.conftest import SCHIPHOL
from tests.viz_app.fake_client import FakeClient
from tests.viz_app.ports import free_port
from viz_app.export import export_json
from viz_app.scene.runway import estimate_runways
from viz_app.scene.terminal import ARROW_NM_PER_MS
from viz_app.server import App, build_app, serve
from viz_app.session import Session


def args_for(path: Path, **kw: object) -> argparse.Namespace:
    """The server's arguments for ``path``; 10,000 particles unless given (a tab's default is
    100,000: tests/viz_app/test_tab_default_mass.py), so that the suite's many runs stay quick."""
    base = dict(flight=path, host="127.0.0.1", port=free_port(), aircraft=None, target=None,
                own=None, ground=None, particles=10_000)
    base.update(kw)
    return argparse.Namespace(**base)


def wait_for(pred, timeout: float = 20.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


def connect(app: App) -> tuple[FakeClient, Session]:
    before = set(app.sessions)
    c = FakeClient(app.port)
    wait_for(lambda: set(app.sessions) - before)
    (cid,) = set(app.sessions) - before
    return c, app.sessions[cid]


@contextmanager
def tab(app: App) -> Iterator[Session]:
    """A browser tab on ``app`` for the duration of the block: its session."""
    c, s = connect(app)
    try:
        yield s
    finally:
        c.close()


@pytest.fixture(scope="module")
def schiphol_app() -> Iterator[App]:
    # the target is given, so the app does not search the hour for a climb (2 s)
    app = build_app(args_for(SCHIPHOL, target="4851b3"))
    yield app
    app.stop()


@pytest.fixture(scope="module")
def climb_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from core.mass.simulate import simulate_climb

    df = simulate_climb("A320", 65000.0, 0.96, noise="n2", seed=3, duration_s=60,
                        wind=(5.0, -3.0))
    path = tmp_path_factory.mktemp("sim") / "climb.csv"
    df.to_csv(path, index=False)
    return path


def profile_tips(session: Session) -> np.ndarray:
    h = session.client.scene.get_handle_by_name("/wind/profile")
    assert h is not None
    pts = np.asarray(h.points)
    return pts[:, 1, :2] - pts[:, 0, :2]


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


def click(button: object) -> None:
    """Press a viser button as the browser would: its callbacks run synchronously."""
    button.value = True  # type: ignore[attr-defined]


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


def test_two_clients_are_independent(schiphol_app: App) -> None:
    (c1, s1), (c2, s2) = connect(schiphol_app), connect(schiphol_app)
    try:
        assert s1 is not s2 and s1.client.client_id != s2.client.client_id
        s2.playback.seek(s1.playback.time_s)
        tips2 = profile_tips(s2)
        s1.wind.controls.alpha.value = 4.0
        s1.playback.controls.time_slider.value = 100
        assert s2.wind.settings.alpha == WindSettings().alpha == s2.wind.controls.alpha.value
        assert s2.playback.time_s != 100
        np.testing.assert_array_equal(profile_tips(s2), tips2)
    finally:
        c1.close()
        c2.close()


def test_bad_actions_do_not_kill_the_server(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        est = s.wind.estimate
        s.wind.controls.alpha.value = -3.0  # out of range: refused, handle put back
        assert s.wind.settings.alpha == 0.5 == s.wind.controls.alpha.value
        assert s.wind.estimate is est
        s.wind.controls.q.value = float("nan")
        assert s.wind.settings.q == WindSettings().q
        s.wind.controls.bin_ft.value = "1"  # a forged choice (a browser can send any value)
        assert s.wind.settings.bin_ft == 500.0 and s.wind.estimate is est
        assert s.wind.controls.bin_ft.value == "500"  # refused: put back
        s.playback.controls.time_slider.value = 10**9  # far past the end: clipped
        assert s.playback.time_s == s.app.duration_s
        s.playback.step(+5)
        assert s.playback.time_s == s.app.duration_s
        s.playback.controls.time_slider.value = -5000
        assert s.playback.time_s == 0 == s.playback.controls.time_slider.value
    c2, s2 = connect(schiphol_app)  # the server still takes new tabs
    c2.close()
    assert s2.wind.estimate is not None


def test_playback_advances_time(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        r = s.redraws
        s.playback.controls.time_slider.value = 600  # one move of the slider: one redraw
        assert s.redraws == r + 1 and s.playback.time_s == 600
        click(s.playback.controls.forward)
        assert s.playback.time_s == 601 == s.playback.controls.time_slider.value
        assert s.redraws == r + 2
        s.playback.step(-1)
        assert s.playback.time_s == 600
        s.playback.controls.speed.value = "60×"
        r0 = s.redraws
        s.playback.toggle()
        assert s.playback.controls.play.label == "Pause"
        wait_for(lambda: s.playback.time_s >= 630, timeout=5.0)
        s.playback.toggle()
        assert s.redraws > r0 and s.playback.controls.play.label == "Play"


def test_scene_content(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        sc = s.client.scene
        for name in ("/tracks/all", "/ground/grid", "/airport/marker", "/wind/profile",
                     "/wind/profile_sigma", "/tracks/target", "/own/pole"):
            assert sc.get_handle_by_name(name) is not None, name
        s.playback.controls.time_slider.value = 1800
        now = s.app.traffic.at(s.now)
        assert len(now.icao24) > 5
        h = sc.get_handle_by_name("/aircraft")
        assert len(np.asarray(h.batched_positions)) == len(now.icao24)
        # aircraft positions are the reports interpolated: within 1 NM of a nearby report
        f = s.app.flight.frame
        near = f[(f["timestamp"] - s.now).abs() <= 10]
        for icao, e in zip(now.icao24[:5], now.east_m[:5], strict=False):
            rep = near[near["icao24"] == icao]
            assert np.min(np.abs(rep["east_m"] - e)) / NM < 1.0


def test_airborne_own_track_is_drawn_from_its_aircraft() -> None:
    app = build_app(args_for(SCHIPHOL, target="4851b3", own="4CA8EA"))
    try:
        assert app.data.own.icao24 == "4ca8ea"
        with tab(app) as s:
            sc = s.client.scene
            assert sc.get_handle_by_name("/tracks/own") is not None
            assert sc.get_handle_by_name("/own/pole") is None  # no ground station
            assert s.wind.estimate is not None and "4ca8ea" in s.wind.status()
    finally:
        app.stop()


def test_runway_of_schiphol_hour(schiphol_flight) -> None:
    # Schiphol's 09/27 (Buitenveldertbaan) is at 087° true; the hour's low reports are on it
    rws = estimate_runways(schiphol_flight)
    assert rws and rws[0].name == "09/27"
    assert abs(rws[0].axis_deg - 87.0) < 3.0
    length = np.hypot(np.diff(rws[0].east_m), np.diff(rws[0].north_m))[0]
    assert 1800.0 <= length <= 4000.0


def test_bad_file_raises_before_any_server(tmp_path: Path) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    args = args_for(bad)
    with pytest.raises(FlightDataError):
        serve(args)
    with socket.socket() as sock:  # the port was never taken
        sock.bind(("127.0.0.1", args.port))


def done(s: Session) -> bool:
    r = s.mass.runner
    return r.done and not r.running and s.mass.controls.progress.value == 100.0


def test_forged_mass_values_are_refused(climb_file: Path) -> None:
    app = build_app(args_for(climb_file, aircraft="A320", particles=1000))
    try:
        with tab(app) as s:
            wait_for(lambda: done(s))
            gen = s.mass.runner.generation
            s.mass.controls.particles.value = "100000000"  # not one of the choices: no new run
            assert s.mass.runner.generation == gen and len(s.mass.runner.snapshots) > 0
            assert s.mass.controls.particles.value == "1000"  # put back at once
            s.mass.controls.seed.value = -7
            assert s.mass.runner.generation == gen and s.mass.controls.seed.value == 0
            # the refusals block nothing: the export records the run's settings
            out = json.loads(export_json(s.state()))["mass"]
            assert (out["particles"], out["seed"], out["icao24"]) == (1000, 0, app.data.target)
            s.mass.controls.seed.value = 4  # and the next change runs
            assert s.mass.runner.generation == gen + 1
    finally:
        app.stop()


def test_mass_filter_reruns_on_noise_model(climb_file: Path) -> None:
    app = build_app(args_for(climb_file))
    try:
        with tab(app) as s:
            assert s.mass.available and app.data.target == "5ab737"
            s.mass.controls.particles.value = "1000"
            wait_for(lambda: done(s))
            first = [x.mass_mean_kg for x in s.mass.runner.snapshots]
            assert len(first) > 30 and s.mass.runner.error == ""
            gen = s.mass.runner.generation
            s.mass.controls.noise.value = "n4"
            assert s.mass.runner.generation == gen + 1
            wait_for(lambda: done(s))
            n4 = [x.mass_mean_kg for x in s.mass.runner.snapshots]
            assert n4 != first
            s.mass.controls.noise.value = "auto"  # same seed, same settings: the same run again
            wait_for(lambda: done(s))
            assert [x.mass_mean_kg for x in s.mass.runner.snapshots] == first
            assert s.mass.runner.truth == {"mass_kg": 65000.0, "eta": 0.96}
    finally:
        app.stop()


def test_one_mass_run_per_user_action(climb_file: Path) -> None:
    from core.mass.settings import MassSettings

    app = build_app(args_for(climb_file, aircraft="A320", particles=1000))
    try:
        with tab(app) as s:
            m, c = s.mass, s.mass.controls
            wait_for(lambda: done(s))
            g = m.runner.generation
            c.noise.value = "n2"  # one change: one run
            assert m.runner.generation == g + 1
            c.kernel.value, c.kernel_sigma.value, c.resampling.value = "paper", 200.0, "systematic"
            c.seed.value = 5
            c.resample_below.value = 0.5  # ESS-threshold resampling
            c.thrust_error.value = 0.05  # σ_T
            c.takeoff_prior.value = "reduced (≥ 75%)"  # the take-off segment's prior
            assert m.runner.generation == g + 8
            assert m.settings == MassSettings(particles=1000, noise_model="n2", kernel="paper",
                                              sigma_kernel_mass_kg=200.0,
                                              resampling="systematic", seed=5,
                                              resample_below=0.5, thrust_error=0.05,
                                              takeoff_eta_floor=0.75)
            wait_for(lambda: done(s))
            params = m.runner.params
            assert params is not None and params.resample_below == 0.5
            assert params.thrust_error == 0.05 and params.takeoff_eta_floor == 0.75
            click(c.reset)  # eight handles back to the defaults: one run
            assert m.runner.generation == g + 9
            assert m.settings == MassSettings(particles=1000) == m.runner.settings
            assert (c.noise.value, c.kernel.value, c.kernel_sigma.value, c.resampling.value,
                    c.seed.value, c.particles.value, c.resample_below.value,
                    c.thrust_error.value, c.takeoff_prior.value) == (
                        "auto", "liu-west", 0.0, "residual", 0, "1000", 1.0, 0.1, "eq. 27")
            wait_for(lambda: done(s))
            params = m.runner.params  # the run after Reset used the defaults
            assert params is not None and params.kernel == "liu-west"
            assert params.resampling == "residual" and params.particles == 1000
            assert params.resample_below == 1.0
    finally:
        app.stop()


def test_truth_beside_a_simulated_file_is_drawn() -> None:
    from tests.conftest import SAMPLES

    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        assert app.data.wind_truth is not None
        with tab(app) as s:
            truth = s.wind.truth_at(s.now)
            assert truth is not None and truth.alt_ft.max() <= s.wind.settings.top_ft
            names = [tr.name for tr in s.wind.panel.profile.figure.data]
            assert "truth" in names
            drawn = next(tr for tr in s.wind.panel.profile.figure.data if tr.name == "truth")
            np.testing.assert_allclose(np.asarray(drawn.x), truth.speed_ms)
    finally:
        app.stop()


def test_learn_tab_question_hides_then_reveals_the_answer(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        lc = s.learn.controls
        assert len(s.learn.questions) >= 5
        lc.question.value = lc.question.options[1]
        q = s.learn.questions[1]
        assert q.prompt in lc.question_text.content and lc.feedback.content == ""
        assert len(lc.answer.options) == len(q.choices) + 1  # "?" and the choices
        wrong = (q.answer + 1) % len(q.choices)
        lc.answer.value = lc.answer.options[1 + wrong]
        s.learn.reveal()
        assert lc.feedback.content.startswith("Not quite")
        lc.answer.value = lc.answer.options[1 + q.answer]
        s.learn.reveal()
        assert lc.feedback.content.startswith("Right")
        lc.stage.value = lc.stage.options[2]
        assert "<math" in lc.text.content
        lc.answer.value = "Z. forged"  # a browser can send any value: refused, nothing breaks
        feedback = lc.feedback.content
        click(lc.reveal)
        assert lc.feedback.content == feedback
        lc.question.value = "99. forged"
        assert lc.question_text.content == f"**{q.prompt}**"


def test_playback_keeps_the_chosen_speed(schiphol_app: App) -> None:
    """60× plays 60 simulated seconds per wall second, however long a redraw takes."""
    with tab(schiphol_app) as s:
        s.playback.controls.time_slider.value = 300
        s.playback.controls.speed.value = "60×"
        start_s, start_wall = s.playback.time_s, time.monotonic()
        s.playback.toggle()
        time.sleep(2.0)
        s.playback.toggle()
        wall = time.monotonic() - start_wall
        advanced = s.playback.time_s - start_s
        assert 0.75 * 60 * (wall - 0.3) <= advanced <= 60 * wall + 6


def test_scene_recording_holds_this_tabs_scene(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        import msgspec
        import zstandard

        def messages(data: bytes) -> list:
            # .viser layout (viser 1.1): uint64 size, zstd of [uint64 n, msgpack(n), buffers]
            raw = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=1 << 30)
            n = int.from_bytes(raw[:8], "little")
            return msgspec.msgpack.decode(raw[8:8 + n])["messages"]

        aircraft = s.client.scene.get_handle_by_name("/aircraft")
        before, r = np.array(aircraft.batched_positions), s.redraws
        rec = messages(s.recording(frames=5))
        # drawn into a recorder: the tab's own scene was neither changed nor redrawn
        assert s.redraws == r
        np.testing.assert_array_equal(aircraft.batched_positions, before)
        names = {m[1].get("name") for m in rec if isinstance(m[1], dict)}
        assert any(str(n).startswith("/") for n in names if n) and len(names) > 20
        times = [m[0] for m in rec]
        assert times == sorted(times) and times[-1] == pytest.approx(0.4)  # 5 frames, 0.1 s
        assert len(messages(schiphol_app.server.get_scene_serializer().serialize())) < len(rec)
