"""One browser tab: the parts that each own one job, composed.

A :class:`Session` is made for every client in ``server.on_client_connect``. It owns the tab's
3-D scene (:class:`TerminalScene`) and composes

- :class:`viz_app.shared.playback.Playback`: the current second, play/pause, speed;
- :class:`viz_app.tabs.wind.tab.WindTab`: wind settings, estimate, controls, panel;
- :class:`viz_app.tabs.mass.tab.MassTab`: mass settings, the background runner, panel;
- :class:`viz_app.tabs.learn.tab.LearnTab`: the stage texts and questions;
- :class:`viz_app.tabs.export.tab.ExportTab`: downloads, screenshot, recording;
- :class:`viz_app.session.noise_tools.NoiseDebugging`: consistency folders in the Wind and Mass
  tabs, Tune from data, the evidence of n1–n4, the Compare tab, the consistency lesson;
- what ``tools`` builds (the server's :class:`viz_app.server.view_tools.ViewTools`): the link of the
  view, presets, the classroom; it applies the tab's link before the first run.

They share the tab's :class:`viz_app.shared.guard.Guard` (one lock, callbacks that do not re-enter
while the program writes handles). The session only connects them: a new time or a new wind
estimate redraws the scene and the panels once (:meth:`Session.redraw`).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import threading
from collections.abc import Callable
from typing import Any

import viser

from core.mass import CLIMB, FilterParams, MassSettings, MassSnapshot
from core.wind import WindEstimate, WindSettings, WindSnapshot
from viz_app.scene.hit_targets import RECENT_S
from viz_app.scene.terminal import TerminalScene, aim_camera
from viz_app.session.legend import add_legend
from viz_app.session.noise_tools import NoiseDebugging
from viz_app.session.tour import CLIMB_STEPS, STEPS, Tour
from viz_app.shared.app_data import AppData
from viz_app.shared.guard import Guard
from viz_app.shared.playback import Playback, PlaybackControls
from viz_app.tabs.export.formats import SessionState
from viz_app.tabs.export.recording import RecordingPlan, plan_recording, record_playback, tab_camera
from viz_app.tabs.export.tab import ExportTab
from viz_app.tabs.learn.tab import LearnTab
from viz_app.tabs.mass.tab import MassTab
from viz_app.tabs.wind.tab import WindTab

log = logging.getLogger("viz_app")

__all__ = ["AppData", "Session"]


class Session:
    """The GUI, scene and state of one client (browser tab)."""

    def __init__(self, app: AppData, client: viser.ClientHandle,
                 server: viser.ViserServer | None = None,
                 tools: Callable[[Session], Any] | None = None) -> None:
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
        self.noise_tools = NoiseDebugging(
            flight=app.flight, target=app.target, aircraft=app.aircraft, own=app.own,
            observations=app.observations, d_nm=app.d_nm, apply_wind=self.apply_wind_settings,
            current=self._current_settings, notify=lambda t, b, _e: self.notify(t, b),
            closed=threading.Event(), choice=self._mass_choice)
        self._wind_seen: WindEstimate | None = None
        self.legend = add_legend(gui)
        self.tabs = tabs = gui.add_tab_group()
        self.tab_labels = ("Wind", "Mass", "Compare", "Learn", "Export")
        with tabs.add_tab("Wind"):
            self.wind = WindTab(app, gui, self.guard, self.redraw)
            with gui.add_folder("Consistency", expand_by_default=True):
                self.noise_tools.build_wind(gui)
        with tabs.add_tab("Mass"):
            self.mass = MassTab(app, gui, client.scene, self.guard,
                                wind=lambda: self.wind.estimate, now=lambda: self.now,
                                on_step=self._on_mass_step, seek=self.playback.seek,
                                name=f"mass-{cid}", on_target=self._target_changed)
            self.terminal.on_pick = self._pick
            if app.mass_available:
                with gui.add_folder("Evidence and coverage", expand_by_default=True):
                    self.noise_tools.build_mass(gui)
        with tabs.add_tab("Compare"):
            self.noise_tools.build_compare(gui)
        with tabs.add_tab("Learn"):
            self.learn = LearnTab(gui, self.guard, app.mass_available,
                                  wind=self._wind_step, mass=self._mass_step,
                                  consistency=self._consistency_lesson,
                                  seek=lambda t: self.playback.seek(t - app.t_start))
        with tabs.add_tab("Export"):
            self.exports = ExportTab(gui, client, self.guard, self.state, self._record,
                                     self.plots)
        # above the tabs; a file of one aircraft gets the mass filter's tour
        steps = CLIMB_STEPS if len(app.flight.aircraft) == 1 and app.mass_available else STEPS
        self.tour = Tour(gui, self.guard, self, order=tabs.order - 0.5, steps=steps)
        # links, presets, classroom (viz_app.server.view_tools): they may set the view below
        self.tools = tools(self) if tools is not None else None
        self._ready = True
        self.playback.seek(self._initial_time())
        if self.tools is not None:
            self.tools.start()
        self.playback.start()
        if not self.mass.runner.generation:  # the view applied may have started it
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

    # --- what the guided tour drives (viz_app.session.tour.Guided) ---------------------------

    def aim(self, close: bool) -> None:
        aim_camera(self.client.camera, self.app.flight, close=close)

    def open_tab(self, label: str) -> None:
        """Show tab ``label`` in the browser (when the session has the tab switcher)."""
        if self.tools is not None:
            self.tools.tab.select(label)

    def play(self, speed: str) -> None:
        self.playback.controls.speed.value = speed  # runs its callback: the playback speed
        if not self.playback.playing:
            self.playback.toggle()

    def pause(self) -> None:
        if self.playback.playing:
            self.playback.toggle()

    def seek(self, t_s: float) -> None:
        self.playback.seek(t_s)

    def show_stage(self, stage: str) -> None:
        self.learn.controls.stage.value = stage

    def set_alpha(self, alpha: float) -> None:
        self.wind.controls.alpha.value = alpha

    def largest_update_second(self) -> float | None:
        """The Learn tab's jump second (largest |K e|) in seconds since the file's start."""
        est = self.wind.estimate
        try:
            k = self.learn.jump_second()
        except ValueError:
            return None
        return None if est is None else est.t0 + k - self.app.t_start

    def climb_start(self) -> float | None:
        seg = self.mass.runner.target_segment()
        return None if seg is None else seg[0] - self.app.t_start

    def set_noise_model(self, model: str) -> None:
        self.mass.controls.noise.value = model  # runs its callback: one new run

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
        self.noise_tools.mass_progress(self.mass.runner, self.mass.step_shown())
        if self.learn.mass_stage:
            self.learn.show()

    # --- the mass target, picked in the scene or the dropdown --------------------------------

    def _pick(self, icao24: str) -> None:
        """A click on an aircraft in the scene (viser's thread pool: never raises)."""
        try:
            self.mass.pick(icao24)
        except Exception as exc:
            log.exception("target pick failed")
            self.notify("Target not changed", str(exc))

    def _target_changed(self, icao24: str | None) -> None:
        self.terminal.set_target(icao24)
        if self._ready:
            self.redraw()

    # --- noise-model tools --------------------------------------------------------------------

    def _mass_choice(self) -> tuple[str | None, str | None, bool]:
        """The Mass tab's target and type, and whether its filter can run on them."""
        with self.lock:
            return self.mass.runner.target, self.mass.runner.aircraft, self.mass.available

    def _current_settings(self) -> tuple[WindEstimate | None, WindSettings, MassSettings | None]:
        """The wind estimate, wind settings and mass settings now (None: no mass filter)."""
        with self.lock:
            mass = self.mass.settings if self.app.mass_available else None
            return self.wind.estimate, self.wind.settings, mass

    def apply_wind_settings(self, settings: WindSettings) -> None:
        """Run the wind filter with ``settings`` (e.g. tuned) and move the sliders there."""
        with self.lock:
            c = self.wind.controls
            new = dataclasses.replace(settings, bin_ft=self.wind.settings.bin_ft)
            with self.guard.writing():
                for h, v in ((c.alpha, new.alpha), (c.q, new.q), (c.r_alt, new.r_alt)):
                    _fit_slider(h, v)
                c.show(new)
            self.wind.apply(new)

    def _consistency_lesson(self) -> str:
        params = self.mass.runner.params
        return self.noise_tools.lesson(self.wind.estimate, self.now, self.mass.runner.snapshots,
                                       self.mass.step_shown(),
                                       None if params is None else params.noise.name)

    # --- redraw -------------------------------------------------------------------------------

    def redraw(self) -> None:
        """Scene, plots, mass step and lesson at the current time."""
        if not self._ready:
            return
        with self.lock:
            t = self.now
            with self.client.atomic():
                traffic = self.app.traffic
                n = self.terminal.show_traffic(traffic.at(t),
                                               [traffic.at(t - dt) for dt in RECENT_S])
                self.terminal.show_wind(self.wind.estimate, t)
            self.wind.show(t)
            if self.wind.estimate is not self._wind_seen:
                self._wind_seen = self.wind.estimate
                self.noise_tools.wind_changed(self.wind.estimate, self.wind.settings, t)
            self.noise_tools.time_changed(self.wind.estimate, t)
            self.playback.show_clock(n)
            self.mass.show()
            self.noise_tools.mass_shown(self.mass.runner.snapshots, self.mass.step_shown())
            self.learn.show()
            self.redraws += 1

    # --- export -------------------------------------------------------------------------------

    def state(self) -> SessionState:
        """A copy of what the exports write: the tab's settings, estimates and time."""
        with self.lock:
            r = self.mass.runner
            perf = r.params.perf if r.params is not None else None
            post, by = r.answer(), r.answered_by()
            answer = None if post is None else post.to_json()
            if answer is not None and by == CLIMB and r.climb is not None:
                answer["mass_at_unix_s"] = r.climb.t_ref  # the whole climb's mass is at t_ref
            return SessionState(
                flight=self.app.flight, wind=self.wind.estimate,
                wind_settings=self.wind.settings, time_s=self.now,
                mass_snapshots=list(r.snapshots),
                mass_settings=r.settings or (self.mass.settings if self.app.mass_available
                                             else None),
                mass_truth=r.truth, target=self.app.target, t_start=self.app.t_start,
                own_track=self.app.own.label,
                aircraft=perf.typecode if perf is not None else self.app.aircraft,
                mass_answer=answer, mass_answered_by=by)

    def plots(self) -> list[Any]:
        """The plots the Screenshot draws under the scene: the Wind tab's, then the Mass tab's."""
        w, m = self.wind.panel, self.mass.panel
        out: list[Any] = [w.profile, w.sigma, w.fig12]
        if self.app.mass_available and m is not None:
            out += [m.cloud_plot, m.mass_plot, m.eta_plot, m.ess_plot]
        return out

    def recording(self, frames: int = 30, whole: bool = False,
                  progress: Callable[[int, int], None] | None = None) -> bytes:
        """This tab's scene as a .viser file (scene only, no GUI), at the tab's camera: the
        terminal area, then ``frames`` frames of playback from the current time at the
        current speed, or the whole file (:func:`viz_app.tabs.export.recording.plan_recording`)."""
        return self._record(whole, progress, frames)[0]

    def _record(self, whole: bool, progress: Callable[[int, int], None] | None = None,
                frames: int = 30) -> tuple[bytes, RecordingPlan]:
        with self.lock:
            plan = plan_recording(self.app, self.now, self.playback.speed, whole, frames)
            wind = self.wind.estimate
        data = record_playback(self.app, wind, plan, tab_camera(self.client, self.server),
                               progress, cancelled=self.playback.closed.is_set)
        return data, plan

    def close(self) -> None:
        if self.tools is not None:
            self.tools.close()
        with self.lock:
            self._ready = False  # a playback tick or a run's news after this draws nothing
        self.playback.close()
        self.mass.close()
        self.noise_tools.close()


def _fit_slider(handle: Any, value: float) -> None:
    """Widen a slider's range (and refine its step) so that ``value`` shows on it."""
    if value > handle.max:
        handle.max = float(f"{value * 1.2:.2g}")
    if 0.0 < value < handle.step:
        handle.step = float(10.0 ** math.floor(math.log10(value)))

