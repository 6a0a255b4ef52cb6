"""The Export tab: the estimates as CSV or JSON, a picture of the scene and plots, a recording.

The formats are :mod:`viz_app.tabs.export.formats` (every setting recorded, files named by flight,
time and settings), the picture :mod:`viz_app.shared.plot_image`, the recording
:mod:`viz_app.tabs.export.recording`; this module wires the buttons to them and to the browser. Each
button has its notice right under it: what was saved (name, size) or why not. The screenshot waits
on the browser and the recording of a whole file takes seconds: both run on a thread of the tab's
own (one at a time each), not under the tab's lock, so the tab keeps playing; the recording shows
its progress."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import viser

from viz_app.shared.client_waits import SCREENSHOT_TIMEOUT_S, ClientWaits
from viz_app.shared.guard import Guard
from viz_app.tabs.export.controls import ExportControls
from viz_app.tabs.export.formats import (
    SessionState,
    export_csv,
    export_json,
    export_name,
    export_settings,
)
from viz_app.tabs.export.recording import MAX_FRAMES, RecordingPlan

log = logging.getLogger("viz_app")

CLIP = "3 s of playback from now"
WHOLE = "the whole file"
Recorder = Callable[[bool, Callable[[int, int], None]], tuple[bytes, RecordingPlan]]


def _size(n: int) -> str:
    return f"{n / 1e6:.1f} MB" if n >= 1e6 else f"{max(1, round(n / 1e3))} kB"


def _header(state: SessionState) -> str:
    """The picture's first line: file, time and the main settings."""
    s = export_settings(state)
    w, m = state.wind_settings, state.mass_settings
    text = (f"{s['flight']}  {s['time_utc']} (+{s['time_s']} s)   wind: α {w.alpha:g}, "
            f"Q {w.q:g}, R_alt {w.r_alt:g}, bins {w.bin_ft:g} ft")
    if m is not None:
        text += (f"   mass: {m.noise_model}, {m.kernel} kernel, seed {m.seed}, "
                 f"N {m.particles:,}")
    return text


class ExportTab:
    """The buttons of the Export tab of one client, each with its notice under it."""

    def __init__(self, gui: viser.GuiApi, client: viser.ClientHandle, guard: Guard,
                 state: Callable[[], SessionState], recording: Recorder,
                 plots: Callable[[], Sequence[Any]] = list) -> None:
        self.client, self._state, self._recording, self._plots = client, state, recording, plots
        self.guard = guard
        self.controls = c = ExportControls.build(gui)
        self.notes = {kind: gui.add_markdown("", order=b.order + 0.3, visible=False)
                      for kind, b in (("csv", c.csv), ("json", c.json), ("png", c.screenshot),
                                      ("viser", c.recording))}
        self.span = gui.add_dropdown(
            "Recording span", (CLIP, WHOLE), initial_value=CLIP, order=c.recording.order - 0.5,
            hint=f"The whole file: at most {MAX_FRAMES} frames, evenly spaced in time")
        self.progress = gui.add_progress_bar(0.0, visible=False, order=c.recording.order + 0.2)
        self.last: dict[str, str] = {}  # file names sent, by kind (tests read them)
        c.csv.on_click(guard.callback(lambda: self._download(export_csv, "csv")))
        c.json.on_click(guard.callback(lambda: self._download(export_json, "json")))
        # waits on the browser: not under the tab's lock, and not on viser's shared pool
        self.waits = ClientWaits(f"screenshot-{client.client_id}")
        c.screenshot.on_click(guard.callback(self.request_screenshot, locked=False))
        self._recording_busy = threading.Lock()
        self.recorder: threading.Thread | None = None
        c.recording.on_click(guard.callback(self.request_recording, locked=False))

    def say(self, kind: str, text: str) -> None:
        """The notice under the button of ``kind`` (csv, json, png, viser)."""
        n = self.notes[kind]
        n.content, n.visible = text, True

    def _send(self, kind: str, name: str, data: bytes, what: str = "") -> None:
        # saved at once: viser's other way is a link in a notice far from the button
        self.client.send_file_download(name, data, save_immediately=True)
        self.last[kind] = name
        self.say(kind, f"Saved **{name}** ({_size(len(data))}){what}")

    def _download(self, fmt: Callable[[SessionState], bytes], ext: str) -> None:
        state = self._state()
        self._send(ext, export_name(state, ext), fmt(state))

    # --- the picture --------------------------------------------------------------------------

    def request_screenshot(self) -> None:
        """Start a screenshot in the tab's own waiting thread; a click while one is pending
        is answered at once."""
        if not self.waits.start(self.screenshot, self._screenshot_failed):
            self.say("png", "Still waiting for the browser's picture of the scene…")
            return
        self.say("png", "Waiting for the browser's picture of the scene…")

    def _screenshot_failed(self, exc: Exception) -> None:
        if isinstance(exc, TimeoutError):
            text = f"Not saved: the browser sent no picture within {SCREENSHOT_TIMEOUT_S:.0f} s"
        else:
            text = f"Not saved: {exc}"
        self.say("png", text)

    def picture(self, scene: Any) -> tuple[SessionState, bytes]:
        """The PNG of ``scene`` (the browser's picture, H×W×3) above the panel's plots."""
        from viz_app.shared.plot_image import compose_png

        state = self._state()
        return state, compose_png(scene, list(self._plots()), _header(state))

    def screenshot(self, timeout_s: float = SCREENSHOT_TIMEOUT_S) -> None:
        img = self.client.get_render(height=720, width=1280, transport_format="png",
                                     timeout=timeout_s)
        state, png = self.picture(img)
        self._send("png", export_name(state, "png"), png,
                   " — the scene and the Wind and Mass plots")

    # --- the recording ------------------------------------------------------------------------

    def request_recording(self) -> None:
        """Record in the background (one at a time), the progress under the button."""
        c = self.controls
        if not self._recording_busy.acquire(blocking=False):
            self.say("viser", "A recording is still being made: see its progress")
            return
        whole = self.span.value == WHOLE
        self.say("viser", "Recording…")
        self.progress.value, self.progress.visible = 0.0, True
        c.recording.disabled = True
        self.recorder = threading.Thread(target=self._record, args=(whole,), daemon=True,
                                         name=f"recording-{self.client.client_id}")
        self.recorder.start()

    def _record(self, whole: bool) -> None:
        c = self.controls
        shown = [0.0]

        def progress(done: int, total: int) -> None:
            now = time.monotonic()
            if now - shown[0] > 0.25 or done == total:  # a few updates a second
                shown[0] = now
                self.progress.value = 100.0 * done / total
                self.say("viser", f"Recording: frame {done} of {total}…")

        try:
            data, plan = self._recording(whole, progress)
            state = self._state()
            kind = "whole" if whole else "clip"
            self._send("viser", export_name(state, "viser", plan.start_s, kind), data,
                       f": {plan.describe()}")
        except Exception as exc:
            log.warning("recording failed: %s", exc, exc_info=True)
            self.say("viser", f"Not saved: {exc}")
        finally:
            self.progress.visible = False
            c.recording.disabled = False
            self._recording_busy.release()
