"""Playback of one tab: the current second, play/pause, the speed, and the thread that plays.

:class:`Playback` owns the time: a slider of seconds since the file's first report, step
buttons, a speed, and a thread that advances the time ``speed / FPS`` seconds every ``1 / FPS``
s while playing. Every change of the time, by the user or by the thread, goes through
:meth:`Playback.seek`, which writes the slider without re-entering its callback and then calls
``on_time`` once.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime

import viser

from viz_app.shared.app_data import AppData
from viz_app.shared.guard import Guard

log = logging.getLogger("viz_app")

FPS = 10.0
SPEEDS = {"1×": 1.0, "10×": 10.0, "30×": 30.0, "60×": 60.0, "300×": 300.0}


@dataclass
class PlaybackControls:
    clock: viser.GuiMarkdownHandle
    time_slider: viser.GuiSliderHandle[int]
    play: viser.GuiButtonHandle
    back: viser.GuiButtonHandle
    forward: viser.GuiButtonHandle
    speed: viser.GuiDropdownHandle[str]

    @classmethod
    def build(cls, gui: viser.GuiApi, duration_s: int, speed: str = "10×") -> PlaybackControls:
        with gui.add_folder("Playback"):
            clock = gui.add_markdown("")
            time_slider = gui.add_slider("Time (s)", 0, max(duration_s, 1), 1, 0)
            play = gui.add_button("Play", hint="Play / pause the time")
            with gui.add_folder("Step", expand_by_default=False):
                back = gui.add_button("◀ Step back", hint="One second back")
                forward = gui.add_button("Step forward ▶", hint="One second on")
            speed_dd = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value=speed)
        return cls(clock, time_slider, play, back, forward, speed_dd)


class Playback:
    """The tab's clock (:attr:`time_s`, seconds since the file's first report)."""

    def __init__(self, app: AppData, controls: PlaybackControls, guard: Guard,
                 on_time: Callable[[], None], name: str = "play") -> None:
        self.app, self.controls, self.guard = app, controls, guard
        self.on_time = on_time
        self.time_s = 0
        self.playing = False
        self.speed = SPEEDS[str(controls.speed.value)]
        self.closed = threading.Event()
        c = controls
        c.time_slider.on_update(guard.callback(lambda: self.seek(c.time_slider.value)))
        c.play.on_click(guard.callback(self.toggle))
        c.back.on_click(guard.callback(lambda: self.step(-1)))
        c.forward.on_click(guard.callback(lambda: self.step(+1)))
        c.speed.on_update(guard.callback(self._on_speed))
        self._thread = threading.Thread(target=self._play_loop, daemon=True, name=name)

    def start(self) -> None:
        """Start the playing thread (it waits while paused)."""
        self._thread.start()

    def close(self) -> None:
        self.closed.set()

    @property
    def now(self) -> float:
        """Current time (unix s)."""
        return self.app.t_start + float(self.time_s)

    def seek(self, time_s: float) -> None:
        """Go to ``time_s`` (clipped to the file's span) and redraw once."""
        with self.guard.lock:
            self.time_s = self.app.clip_time(time_s)
            with self.guard.writing():
                self.controls.time_slider.value = self.time_s
            self.on_time()

    def step(self, ds: int) -> None:
        with self.guard.lock:
            self.seek(self.time_s + ds)

    def toggle(self) -> None:
        with self.guard.lock:
            self.playing = not self.playing
            self.controls.play.label = "Pause" if self.playing else "Play"

    def _on_speed(self) -> None:
        self.speed = SPEEDS[str(self.controls.speed.value)]

    def show_clock(self, aircraft_in_air: int) -> None:
        stamp = datetime.fromtimestamp(self.now, UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
        self.controls.clock.content = (f"**{stamp}** · +{self.time_s} s · {aircraft_in_air} "
                                       "aircraft in the air")

    def _play_loop(self) -> None:
        """Advance by speed × the wall time since the last tick, so a slow redraw (software
        WebGL, a big particle cloud) skips seconds instead of slowing the clock down."""
        acc = 0.0
        last = time.monotonic()
        while not self.closed.wait(1.0 / FPS):
            now = time.monotonic()
            elapsed, last = now - last, now
            if not self.playing:
                acc = 0.0
                continue
            acc += self.speed * min(elapsed, 1.0)
            ds = int(acc)
            if ds < 1:
                continue
            acc -= ds
            try:
                with self.guard.lock:
                    if self.time_s >= self.app.duration_s:
                        self.toggle()
                        continue
                    self.step(ds)
            except Exception:
                log.debug("playback step failed", exc_info=True)
