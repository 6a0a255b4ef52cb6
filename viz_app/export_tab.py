"""The Export tab: the estimates as CSV or JSON, a screenshot, a recording of the scene.

The formats are :mod:`viz_app.export`; this module only wires the buttons to them and to the
browser. A recording (``.viser``, scene only, played back by viser's own player) is drawn into
a recorder of its own, a viser server on a free loopback port that lives for the export: viser
1.1 serializes only a server's scene, while each tab draws into its client's scene, and a
recorder leaves the tab's live scene untouched.
"""

from __future__ import annotations

import contextlib
import io
import socket
from collections.abc import Callable, Iterator

import viser

from viz_app.client_waits import SCREENSHOT_TIMEOUT_S, ClientWaits
from viz_app.controls import ExportControls, Guard
from viz_app.export import SessionState, export_csv, export_json

SceneDrawer = Callable[[viser.SceneApi, Callable[[float], None]], None]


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


def record_scene(draw: SceneDrawer, camera: viser.ViserServer | None = None) -> bytes:
    """A ``.viser`` recording of what ``draw(scene, sleep)`` draws; ``sleep(dt)`` advances the
    recording's clock. ``camera``: a server whose initial camera the recording opens with."""
    with _quiet():
        rec = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        if camera is not None:
            cam, src = rec.initial_camera, camera.initial_camera
            cam.position, cam.look_at = tuple(src.position), tuple(src.look_at)
            if src.up is not None:
                cam.up = tuple(src.up)
        serializer = rec.get_scene_serializer()
        draw(rec.scene, serializer.insert_sleep)
        return serializer.serialize()
    finally:
        with _quiet():
            rec.stop()


class ExportTab:
    """The buttons of the Export tab of one client."""

    def __init__(self, gui: viser.GuiApi, client: viser.ClientHandle, guard: Guard,
                 state: Callable[[], SessionState], recording: Callable[[], bytes]) -> None:
        self.client, self._state, self._recording = client, state, recording
        self.guard = guard
        self.controls = c = ExportControls.build(gui)
        c.csv.on_click(guard.callback(lambda: self._download(export_csv, "csv")))
        c.json.on_click(guard.callback(lambda: self._download(export_json, "json")))
        # waits on the browser: not under the tab's lock, and not on viser's shared pool
        self.waits = ClientWaits(f"screenshot-{client.client_id}")
        c.screenshot.on_click(guard.callback(self.request_screenshot, locked=False))
        c.recording.on_click(guard.callback(self._send_recording, locked=False))

    def _download(self, fmt: Callable[[SessionState], bytes], ext: str) -> None:
        self.client.send_file_download(f"viz-app-estimates.{ext}", fmt(self._state()))

    def request_screenshot(self) -> None:
        """Start a screenshot in the tab's own waiting thread; a click while one is pending
        is answered at once."""
        if not self.waits.start(self.screenshot, self._screenshot_failed):
            self.guard.notify("Screenshot", "still waiting for the browser's picture")

    def _screenshot_failed(self, exc: Exception) -> None:
        if isinstance(exc, TimeoutError):
            self.guard.notify("Screenshot", f"the browser sent no picture within "
                                       f"{SCREENSHOT_TIMEOUT_S:.0f} s")
        else:
            self.guard.notify("Screenshot", f"not taken: {exc}")

    def screenshot(self, timeout_s: float = SCREENSHOT_TIMEOUT_S) -> None:
        from PIL import Image

        img = self.client.get_render(height=720, width=1280, transport_format="png",
                                     timeout=timeout_s)
        buf = io.BytesIO()
        Image.fromarray(img).save(buf, format="PNG")
        self.client.send_file_download("viz-app-screenshot.png", buf.getvalue())

    def _send_recording(self) -> None:
        self.client.send_file_download("viz-app-scene.viser", self._recording())
