"""Headless tests of a tab's session against a real viser server: clients, playback, the scene,
the mass and learn controls through the session.

Each test connects websocket clients (tests/viz_app/fake_client.py) so that viser builds a real
per-client GUI and scene; setting a handle's ``value`` from Python runs its callbacks
synchronously, as a browser change would. The oracle for the redraws is the wind core run
independently with the same settings.
"""

from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import numpy as np
import pytest

from core.errors import FlightDataError
from core.units import NM
from core.wind.estimate import WindSettings
from tests.conftest import SCHIPHOL
from tests.viz_app.conftest import args_for, click, connect, done, profile_tips, tab, wait_for
from viz_app.scene.runway import estimate_runways
from viz_app.server.serve import App, build_app, serve
from viz_app.tabs.export.formats import export_json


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
