"""Headless tests of the app's session logic against a real viser server.

Each test connects websocket clients (tests/viz_app/fake_client.py) so that viser builds a real
per-client GUI and scene; setting a handle's ``value`` from Python runs its callbacks
synchronously, as a browser change would. The oracle for the redraws is the wind core run
independently with the same settings.
"""

from __future__ import annotations

import argparse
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
from viz_app.scene.runway import estimate_runways
from viz_app.scene.terminal import ARROW_NM_PER_MS
from viz_app.server import App, build_app, serve
from viz_app.session import Session


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def args_for(path: Path, **kw: object) -> argparse.Namespace:
    base = dict(flight=path, host="127.0.0.1", port=free_port(), aircraft=None, target=None,
                own=None, ground=None)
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
        s.time_slider.value = 1800
        tips0 = profile_tips(s)
        rev0, sigma0 = s.wind_panel.revision, [a.copy() for a in s.wind_panel.sigma.data]
        s.alpha.value = 3.0
        assert s.settings.alpha == 3.0 and s.wind is not None
        # oracle: the core run on its own with the same settings, at the same second
        ref = estimate_wind(s.app.flight, WindSettings(alpha=3.0), s.app.own)
        k = int(np.floor(s.now - ref.t0))
        p = ref.at_seconds([k])
        tips = profile_tips(s)
        np.testing.assert_allclose(np.hypot(*tips.T), p.speed_ms[0] * ARROW_NM_PER_MS,
                                   rtol=1e-4, atol=1e-5)
        assert not np.allclose(tips, tips0)  # the scene changed
        assert s.wind_panel.revision > rev0  # the profile plot was redrawn
        sigma = s.wind_panel.sigma.data  # √P over time follows the new α
        assert any(not np.allclose(a, b) for a, b in zip(sigma[1:], sigma0[1:], strict=True))
        _, var = ref.runs["speed"].states_at(np.rint(sigma[0] * 60.0).astype(np.int64))
        np.testing.assert_allclose(np.vstack(sigma[1:]).T, np.sqrt(var), rtol=1e-6)


def test_q_and_bin_width_rerun(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        s.q.value = 0.05
        assert s.wind.settings.q == 0.05
        s.bin_ft.value = "1000"
        assert s.wind.bins.n == 11 and len(profile_tips(s)) == 11
        assert s.wind_panel.bin.options[1] == "1000"
        s.reset_wind()
        assert s.settings == WindSettings() and s.wind.bins.n == 21


def test_two_clients_are_independent(schiphol_app: App) -> None:
    (c1, s1), (c2, s2) = connect(schiphol_app), connect(schiphol_app)
    try:
        assert s1 is not s2 and s1.client.client_id != s2.client.client_id
        s2.time_slider.value = s1.time_s = int(s1.time_slider.value)
        tips2 = profile_tips(s2)
        s1.alpha.value = 4.0
        s1.time_slider.value = 100
        assert s2.settings.alpha == WindSettings().alpha and s2.alpha.value == 0.5
        assert s2.time_s != 100
        np.testing.assert_array_equal(profile_tips(s2), tips2)
    finally:
        c1.close()
        c2.close()


def test_bad_actions_do_not_kill_the_server(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        est = s.wind
        s.alpha.value = -3.0  # out of range: refused, handle put back
        assert s.settings.alpha == 0.5 and s.alpha.value == 0.5 and s.wind is est
        s.q.value = float("nan")
        assert s.settings.q == WindSettings().q
        s.bin_ft.value = "1"  # a forged choice (the browser can send any value): refused
        assert s.settings.bin_ft == 500.0 and s.wind is est and s.bin_ft.value == "500"
        s.time_slider.value = 10**9  # far past the end: clipped when stepping
        s.step(+5)
        assert s.time_s == s.app.duration_s
    c2, s2 = connect(schiphol_app)  # the server still takes new tabs
    c2.close()
    assert s2.wind is not None


def test_playback_advances_time(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        s.time_slider.value = 600
        s.step(+1)
        assert s.time_s == 601
        s.step(-1)
        assert s.time_s == 600
        s.speed_dd.value = "60×"
        r0 = s.redraws
        s.toggle_play()
        assert s.play_button.label == "Pause"
        wait_for(lambda: s.time_s >= 630, timeout=5.0)
        s.toggle_play()
        assert s.redraws > r0 and s.play_button.label == "Play"


def test_scene_content(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        sc = s.client.scene
        for name in ("/tracks/all", "/ground/grid", "/airport/marker", "/wind/profile",
                     "/wind/profile_sigma", "/tracks/target", "/own/pole"):
            assert sc.get_handle_by_name(name) is not None, name
        s.time_slider.value = 1800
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
    th = s.mass_thread
    return th is not None and not th.is_alive() and s.progress.value == 100.0


def test_forged_mass_values_are_refused(climb_file: Path) -> None:
    app = build_app(args_for(climb_file, aircraft="A320", particles=1000))
    try:
        with tab(app) as s:
            wait_for(lambda: s.mass_snapshots and s.progress.value >= 100.0)
            gen = s.mass_generation
            s.particles.value = "100000000"  # not one of the choices: no new run
            assert s.mass_generation == gen and len(s.mass_snapshots) > 0
            s.seed.value = -7
            assert s.mass_generation == gen
    finally:
        app.stop()


def test_mass_filter_reruns_on_noise_model(climb_file: Path) -> None:
    app = build_app(args_for(climb_file))
    try:
        with tab(app) as s:
            assert s.mass_available and app.data.target == "5ab737"
            s.particles.value = "1000"
            wait_for(lambda: done(s))
            first = [x.mass_mean_kg for x in s.mass_snapshots]
            assert len(first) > 30 and s.mass_error == ""
            gen = s.mass_generation
            s.noise.value = "n4"
            assert s.mass_generation == gen + 1
            wait_for(lambda: done(s))
            n4 = [x.mass_mean_kg for x in s.mass_snapshots]
            assert n4 != first
            s.noise.value = "auto"  # same seed, same settings: the same run again
            wait_for(lambda: done(s))
            assert [x.mass_mean_kg for x in s.mass_snapshots] == first
            assert s.mass_truth == {"mass_kg": 65000.0, "eta": 0.96}
    finally:
        app.stop()


def test_truth_beside_a_simulated_file_is_drawn() -> None:
    from tests.conftest import SAMPLES

    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        assert app.data.wind_truth is not None
        with tab(app) as s:
            truth = s._truth_at(s.now)
            assert truth is not None and truth.alt_ft.max() <= s.settings.top_ft
            names = [tr.name for tr in s.wind_panel.profile.figure.data]
            assert "truth" in names
            drawn = next(tr for tr in s.wind_panel.profile.figure.data if tr.name == "truth")
            np.testing.assert_allclose(np.asarray(drawn.x), truth.speed_ms)
    finally:
        app.stop()


def test_learn_tab_question_hides_then_reveals_the_answer(schiphol_app: App) -> None:
    with tab(schiphol_app) as s:
        assert len(s.questions) >= 5
        s.question.value = s.question.options[1]
        q = s.questions[1]
        assert q.prompt in s.question_text.content and s.feedback.content == ""
        assert len(s.answer.options) == len(q.choices) + 1  # "?" and the choices
        wrong = (q.answer + 1) % len(q.choices)
        s.answer.value = s.answer.options[1 + wrong]
        s.reveal_answer()
        assert s.feedback.content.startswith("Not quite")
        s.answer.value = s.answer.options[1 + q.answer]
        s.reveal_answer()
        assert s.feedback.content.startswith("Right")
        s.stage.value = s.stage.options[2]
        assert "<math" in s.learn.content


def test_playback_keeps_the_chosen_speed(schiphol_app: App) -> None:
    """60× plays 60 simulated seconds per wall second, however long a redraw takes."""
    with tab(schiphol_app) as s:
        s.time_slider.value = 300
        s.speed_dd.value = "60×"
        start_s, start_wall = s.time_s, time.monotonic()
        s.toggle_play()
        time.sleep(2.0)
        s.toggle_play()
        wall = time.monotonic() - start_wall
        advanced = s.time_s - start_s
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

        rec = messages(s.recording(frames=5))
        names = {m[1].get("name") for m in rec if isinstance(m[1], dict)}
        assert any(str(n).startswith("/") for n in names if n) and len(names) > 20
        times = [m[0] for m in rec]
        assert times == sorted(times) and times[-1] == pytest.approx(0.4)  # 5 frames, 0.1 s
        assert len(messages(schiphol_app.server.get_scene_serializer().serialize())) < len(rec)
