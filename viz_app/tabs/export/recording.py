"""A ``.viser`` recording of a tab's scene: a short clip from the current time, or the whole file.

A recording (scene only, played back by viser's own player) is drawn into a recorder of its
own, a viser server on a free loopback port that lives for the export: viser 1.1 serializes
only a server's scene, while each tab draws into its client's scene, and a recorder leaves the
tab's live scene untouched. The recorder opens at the camera the tab looks through (or the
server's initial camera before the browser has reported one).

:func:`plan_recording` chooses the frames: a clip is ``frames`` frames from the current time at
the tab's playback speed; the whole file is one frame every :attr:`RecordingPlan.step_s`
seconds of flight, at most :data:`MAX_FRAMES` frames (a 58-minute file: a frame every 6 s),
so a recording of any file stays within a bounded size. Either plays at :data:`FPS` frames a
second.
"""

from __future__ import annotations

import contextlib
import io
import math
import socket
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import viser

from core.wind import WindEstimate
from viz_app.scene.terminal import TerminalScene
from viz_app.shared.app_data import AppData
from viz_app.shared.playback import FPS

MAX_FRAMES = 600  # whole-file recordings: at most a minute of playback at FPS
Vec3 = tuple[float, float, float]
Camera = tuple[Vec3, Vec3, Vec3 | None]  # position, look-at, up
SceneDrawer = Callable[[viser.SceneApi, Callable[[float], None]], None]


@dataclass(frozen=True)
class RecordingPlan:
    """Frames at ``start_s + i · step_s`` (unix s), ``i < frames``, each shown 1/FPS s."""

    start_s: float
    step_s: float
    frames: int

    @property
    def end_s(self) -> float:
        return self.start_s + (self.frames - 1) * self.step_s

    @property
    def speed(self) -> float:
        """Flight seconds per playback second."""
        return self.step_s * FPS

    def describe(self) -> str:
        return (f"{self.frames} frames, one every {self.step_s:g} s of flight, played at "
                f"{FPS:g} frames/s ({self.speed:g}×)")


def plan_recording(app: AppData, now_s: float, speed: float, whole: bool,
                   frames: int = 30) -> RecordingPlan:
    """The whole file (:data:`MAX_FRAMES` at most) or ``frames`` frames from ``now_s`` at
    ``speed`` (a paused tab's speed still spaces the frames)."""
    if whole:
        step = float(max(1, math.ceil(app.duration_s / (MAX_FRAMES - 1))))
        return RecordingPlan(app.t_start, step, int(app.duration_s // step) + 1)
    return RecordingPlan(float(now_s), max(float(speed), 1e-3) / FPS, max(1, int(frames)))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """viser prints a banner on start and a line on stop, even when not verbose: a recorder
    is no server for the user, so those lines are dropped."""
    with contextlib.redirect_stdout(io.StringIO()):
        yield


def tab_camera(client: viser.ClientHandle, server: viser.ViserServer | None) -> Camera | None:
    """The pose the tab's browser last reported, else the server's initial camera."""
    try:
        cam = client.camera
        pose = (_vec(cam.position), _vec(cam.look_at), _vec(cam.up_direction))
        if any(pose[0]) or any(pose[1]):  # zeros: never reported (python -O skips the assert)
            return pose
    except AssertionError:  # viser: no camera message from this browser yet
        pass
    if server is None:
        return None
    ini = server.initial_camera
    return _vec(ini.position), _vec(ini.look_at), None if ini.up is None else _vec(ini.up)


def _vec(v: Any) -> Vec3:
    x, y, z = (float(c) for c in v)
    return x, y, z


def record_scene(draw: SceneDrawer, camera: Camera | None = None) -> bytes:
    """A ``.viser`` recording of what ``draw(scene, sleep)`` draws; ``sleep(dt)`` advances the
    recording's clock. ``camera``: the pose (position, look-at, up) it opens with."""
    with _quiet():
        rec = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        if camera is not None:
            cam = rec.initial_camera
            cam.position, cam.look_at = camera[0], camera[1]
            if camera[2] is not None:
                cam.up = camera[2]
        serializer = rec.get_scene_serializer()
        draw(rec.scene, serializer.insert_sleep)
        return serializer.serialize()
    finally:
        with _quiet():
            rec.stop()


def record_playback(app: AppData, wind: WindEstimate | None, plan: RecordingPlan,
                    camera: Camera | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    cancelled: Callable[[], bool] = lambda: False) -> bytes:
    """The terminal area, then the frames of ``plan`` (traffic and wind at each frame's time);
    ``progress(done, total)`` after each frame; a ``cancelled()`` run stops early."""

    def draw(scene: viser.SceneApi, sleep: Callable[[float], None]) -> None:
        terminal = TerminalScene(scene, app.flight, app.own, app.target, app.runways)
        terminal.draw_static()
        for i in range(plan.frames):
            if cancelled():
                return
            t = plan.start_s + i * plan.step_s
            terminal.show_traffic(app.traffic.at(t))
            terminal.show_wind(wind, t)
            sleep(1.0 / FPS)
            if progress is not None:
                progress(i + 1, plan.frames)

    return record_scene(draw, camera)


__all__ = ["MAX_FRAMES", "Camera", "RecordingPlan", "plan_recording", "record_playback",
           "record_scene", "tab_camera"]
