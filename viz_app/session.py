"""One browser tab: the parts that each own one job, composed.

A :class:`Session` is made for every client in ``server.on_client_connect``. It owns the tab's
3-D scene (:class:`TerminalScene`) and composes

- :class:`viz_app.playback.Playback`: the current second, play/pause, speed;
- :class:`viz_app.wind_tab.WindTab`: wind settings, estimate, controls, panel;
- :class:`viz_app.mass_tab.MassTab`: mass settings, the background runner, panel;
- :class:`viz_app.learn.LearnTab`: the stage texts and questions;
- :class:`viz_app.export_tab.ExportTab`: downloads, screenshot, recording.

They share the tab's :class:`viz_app.controls.Guard` (one lock, callbacks that do not re-enter
while the program writes handles). The session only connects them: a new time or a new wind
estimate redraws the scene and the panels once (:meth:`Session.redraw`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import viser

from core.mass import FilterParams, MassSnapshot
from core.wind import WindEstimate, WindSnapshot
from viz_app.app_data import AppData
from viz_app.controls import Guard, PlaybackControls
from viz_app.export import SessionState
from viz_app.export_tab import ExportTab, record_scene
from viz_app.learn import LearnTab
from viz_app.legend import add_legend
from viz_app.mass_tab import MassTab
from viz_app.playback import FPS, Playback
from viz_app.scene.terminal import TerminalScene
from viz_app.tour import Tour
from viz_app.wind_tab import WindTab

log = logging.getLogger("viz_app")

__all__ = ["AppData", "Session"]


class Session:
    """The GUI, scene and state of one client (browser tab)."""

    def __init__(self, app: AppData, client: viser.ClientHandle,
                 server: viser.ViserServer | None = None) -> None:
        self.app, self.client, self.server = app, client, server
        self.guard = Guard(self.notify)
        self.lock = self.guard.lock
        self.redraws = 0  # counts time redraws (tests, benchmarks)
        self._ready = False  # no redraw before every part exists
        cid = client.client_id
        gui = client.gui
        self.terminal = TerminalScene(client.scene, app.flight, app.own, app.target,
                                      app.runways)
        self.terminal.draw_static()
        self.playback = Playback(app, PlaybackControls.build(gui, app.duration_s), self.guard,
                                 self.redraw, name=f"play-{cid}")
        self.legend = add_legend(gui)
        tabs = gui.add_tab_group()
        with tabs.add_tab("Wind"):
            self.wind = WindTab(app, gui, self.guard, self.redraw)
        with tabs.add_tab("Mass"):
            self.mass = MassTab(app, gui, client.scene, self.guard,
                                wind=lambda: self.wind.estimate, now=lambda: self.now,
                                on_step=self._on_mass_step, seek=self.playback.seek,
                                name=f"mass-{cid}")
        with tabs.add_tab("Learn"):
            self.learn = LearnTab(gui, self.guard, app.mass_available,
                                  wind=self._wind_step, mass=self._mass_step)
        with tabs.add_tab("Export"):
            self.exports = ExportTab(gui, client, self.guard, self.state, self.recording)
        self.tour = Tour(gui, self.guard, self)
        self._ready = True
        self.playback.seek(self._initial_time())
        self.playback.start()
        self.mass.restart()

    def _initial_time(self) -> float:
        seg = self.mass.runner.target_segment()
        if seg is not None:
            return seg[0] - self.app.t_start + 20
        return self.app.duration_s // 2

    def notify(self, title: str, body: str, error: bool = True) -> None:
        try:
            self.client.add_notification(title, body, auto_close_seconds=6.0,
                                         color="red" if error else "blue")
        except Exception:
            log.debug("notification not sent", exc_info=True)

    # --- what the parts read from each other --------------------------------------------------

    @property
    def now(self) -> float:
        """Current time (unix s)."""
        return self.playback.now

    def _wind_step(self) -> tuple[WindSnapshot | None, WindEstimate | None]:
        return self.wind.snapshot(self.now), self.wind.estimate

    def _mass_step(self) -> tuple[MassSnapshot | None, FilterParams | None]:
        return self.mass.snapshot_shown(), self.mass.runner.params

    def _on_mass_step(self) -> None:
        if self.learn.mass_stage:
            self.learn.show()

    # --- redraw -------------------------------------------------------------------------------

    def redraw(self) -> None:
        """Scene, plots, mass step and lesson at the current time."""
        if not self._ready:
            return
        with self.lock:
            t = self.now
            with self.client.atomic():
                n = self.terminal.show_traffic(self.app.traffic.at(t))
                self.terminal.show_wind(self.wind.estimate, t)
            self.wind.show(t)
            self.playback.show_clock(n)
            self.mass.show()
            self.learn.show()
            self.redraws += 1

    # --- export -------------------------------------------------------------------------------

    def state(self) -> SessionState:
        """A copy of what the exports write."""
        with self.lock:
            r = self.mass.runner
            return SessionState(
                flight=self.app.flight, wind=self.wind.estimate,
                wind_settings=self.wind.settings, time_s=self.now,
                mass_snapshots=list(r.snapshots),
                mass_settings=r.settings,
                mass_truth=r.truth, target=self.app.target)

    def recording(self, frames: int = 30) -> bytes:
        """This tab's scene as a .viser file (scene only, no GUI): the terminal area, then
        ``frames`` frames of playback from the current time at the current speed."""
        with self.lock:
            t0, speed, wind = self.now, self.playback.speed, self.wind.estimate
        dt = 1.0 / FPS
        app = self.app

        def draw(scene: viser.SceneApi, sleep: Callable[[float], None]) -> None:
            terminal = TerminalScene(scene, app.flight, app.own, app.target, app.runways)
            terminal.draw_static()
            for i in range(frames):
                t = t0 + i * speed * dt
                terminal.show_traffic(app.traffic.at(t))
                terminal.show_wind(wind, t)
                sleep(dt)

        return record_scene(draw, camera=self.server)

    def close(self) -> None:
        self.playback.close()
        self.mass.close()

