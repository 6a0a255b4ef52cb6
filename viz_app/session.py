"""One browser tab: its own parameters, playback, filter runs and scene.

:class:`AppData` is loaded once per server and only read afterwards. :class:`Session` is made
for every client in ``server.on_client_connect``; viser runs GUI callbacks on a thread pool, so
all mutable state of a session sits behind ``self.lock`` (an RLock: a callback may set another
handle's value, which runs that handle's callbacks synchronously in the same thread).

Reruns:
- a wind control (α, Q, R_alt, bin width) reruns the wind filter over the whole file with the
  other settings unchanged, synchronously (≈0.15 s on the Schiphol hour), then redraws;
  several quick changes coalesce: a callback that finds the estimate already up to date with
  the handles' values does nothing;
- a mass control (noise model, particles, kernel σ, resampling, seed) restarts the particle
  filter from the start with the same seed in a background thread of the session; the
  previous run is abandoned (a generation counter), progress shows in a progress bar and the
  page never waits on it. The mass filter uses the wind profile of the moment it starts for a
  target without an air vector (``core.mass.segment``).

Playback is a slider of seconds since the file's first report, buttons, and a thread that
advances it ``speed / FPS`` seconds every ``1 / FPS`` s while playing.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np
import viser

from core.flight import Flight
from core.mass.estimate import EVIDENCE, prepare_mass_run
from core.mass.filter import KERNELS, run_mass_filter
from core.mass.noise import NOISE_MODELS
from core.mass.segment import NO_CLIMB, climb_segment, pick_target
from core.resampling import RESAMPLERS
from core.wind.estimate import WindEstimate, WindSettings, estimate_wind
from core.wind.observations import WindObservations, wind_observations
from core.wind.own_track import OwnTrack
from core.wind.truth import WindTruthTable, truth_beside
from viz_app.export import export_csv, export_json
from viz_app.lessons import (
    MASS_STAGES,
    WIND_STAGES,
    mass_lesson,
    mass_questions,
    wind_lesson,
    wind_questions,
)
from viz_app.noise_debugging import NoiseDebugging
from viz_app.panels.mass import MassPanel
from viz_app.panels.wind import WindPanel, WindTruth
from viz_app.scene.runway import Runway, estimate_runways
from viz_app.scene.terminal import TerminalScene
from viz_app.scene.traffic import Traffic

log = logging.getLogger("viz_app")

FPS = 10.0
SPEEDS = {"1×": 1.0, "10×": 10.0, "30×": 30.0, "60×": 60.0, "300×": 300.0}
PARTICLES = ("1000", "10000", "100000")
NOISE_CHOICES = ("auto", *NOISE_MODELS, EVIDENCE)
BIN_WIDTHS = ("250", "500", "1000")
CONSISTENCY_STAGE = "consistency: NIS and evidence"


def _fit_slider(handle: Any, value: float) -> None:
    """Widen a slider's range (and refine its step) so that ``value`` shows on it."""
    if value > handle.max:
        handle.max = float(f"{value * 1.2:.2g}")
    if 0.0 < value < handle.step:
        handle.step = float(10.0 ** np.floor(np.log10(value)))


# --- shared, read-only data of the server ---------------------------------------------------


@dataclass
class AppData:
    """What every session reads: the flight and what is derived from it once."""

    flight: Flight
    own: OwnTrack
    target: str | None  # icao24 of the mass-estimation target
    aircraft: str | None  # type override for the mass filter
    observations: WindObservations
    d_nm: np.ndarray  # the observations' distances to the own track (NM), eq. 10
    traffic: Traffic
    runways: list[Runway]
    t_start: float  # unix s of the first report
    duration_s: int
    wind_truth: WindTruthTable | None = None  # a simulator's known profile beside the file
    mass_note: str = ""  # why the mass filter does not apply, when it does not
    particles: int = 10000  # the mass filter's particle count a new tab starts with

    @classmethod
    def load(cls, flight: Flight, own: OwnTrack, target: str | None = None,
             aircraft: str | None = None, particles: int = 10000) -> AppData:
        t = flight.frame["timestamp"].to_numpy(dtype=float)
        obs = wind_observations(flight)
        note = ""
        if target is None:
            try:
                target = pick_target(flight)
            except Exception as exc:
                note = f"no target: {exc}"
            if target is None and not note:
                note = NO_CLIMB
        return cls(flight=flight, own=own, target=target.lower() if target else None,
                   aircraft=aircraft, observations=obs,
                   d_nm=own.distance_nm(obs.east_m, obs.north_m),
                   traffic=Traffic(flight), runways=estimate_runways(flight),
                   t_start=float(np.floor(t.min())),
                   duration_s=int(np.ceil(t.max()) - np.floor(t.min())),
                   mass_note=note, particles=particles, wind_truth=truth_beside(flight.path))


@dataclass
class SessionState:
    """What the export functions read (viz_app.export)."""

    flight: Flight
    wind: WindEstimate | None
    wind_settings: WindSettings
    time_s: float  # unix s of the current time
    mass_snapshots: list = field(default_factory=list)
    mass_settings: dict = field(default_factory=dict)
    mass_truth: dict | None = None
    target: str | None = None


class Session:
    """The GUI, scene and state of one client (browser tab)."""

    def __init__(self, app: AppData, client: viser.ClientHandle,
                 server: viser.ViserServer | None = None) -> None:
        self.app, self.client, self.server = app, client, server
        self.lock = threading.RLock()
        self.closed = threading.Event()
        self.settings = WindSettings()
        self.wind: WindEstimate | None = None
        self.wind_error = ""
        self.time_s = 0
        self.playing = False
        self.speed = 10.0
        self.redraws = 0  # counts time redraws (tests, benchmarks)
        self.mass_snapshots: list = []
        self.mass_generation = 0
        self.mass_thread: threading.Thread | None = None
        self.mass_error = ""
        self.mass_truth: dict | None = None
        self.mass_segment: tuple[float, float] | None = None
        self.mass_panel: Any = None
        gui, scene = client.gui, client.scene
        self.terminal = TerminalScene(scene, app.flight, app.own, app.target, app.runways)
        self.terminal.draw_static()
        self._rerun_wind(notify=False)
        self.noise_tools = NoiseDebugging(
            flight=app.flight, target=app.target, aircraft=app.aircraft, own=app.own,
            observations=app.observations, d_nm=app.d_nm, apply_wind=self.apply_wind_settings,
            current=self._current_settings, notify=self.notify, closed=self.closed)
        self._build_gui(gui)
        self.time_s = self._initial_time()
        self.time_slider.value = self.time_s
        self.wind_panel.set_estimate(self.wind) if self.wind is not None else None
        self.noise_tools.wind_changed(self.wind, self.settings, self.now)
        self.redraw_time()
        self.player = threading.Thread(target=self._play_loop, daemon=True,
                                       name=f"play-{client.client_id}")
        self.player.start()
        if self.mass_available:
            self.restart_mass()

    # --- GUI ----------------------------------------------------------------------------------

    def _build_gui(self, gui: viser.GuiApi) -> None:
        app = self.app
        with gui.add_folder("Playback"):
            self.clock = gui.add_markdown("")
            self.time_slider = gui.add_slider("Time (s)", 0, max(app.duration_s, 1), 1, 0)
            self.play_button = gui.add_button("Play", hint="Play / pause the time")
            with gui.add_folder("Step", expand_by_default=True):
                self.back_button = gui.add_button("◀ Step back", hint="One second back")
                self.fwd_button = gui.add_button("Step forward ▶", hint="One second on")
            self.speed_dd = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value="10×")
        self.time_slider.on_update(self._safe(lambda _: self._on_time()))
        self.play_button.on_click(self._safe(lambda _: self.toggle_play()))
        self.back_button.on_click(self._safe(lambda _: self.step(-1)))
        self.fwd_button.on_click(self._safe(lambda _: self.step(+1)))
        self.speed_dd.on_update(self._safe(lambda _: self._on_speed()))

        tabs = gui.add_tab_group()
        with tabs.add_tab("Wind"):
            s = self.settings
            self.alpha = gui.add_slider("α (per NM)", 0.0, 5.0, 0.05, s.alpha,
                                        hint="(m/s)² added to R per NM from the own track, "
                                             "eq. 10")
            self.q = gui.add_slider("Q", 0.0, 0.1, 0.001, s.q,
                                    hint="(m/s)² added to P every second, eq. 12")
            self.r_alt = gui.add_slider("R_alt", 0.0, 25.0, 0.25, s.r_alt,
                                        hint="(m/s)² of a report on the own track, eq. 10")
            self.bin_ft = gui.add_dropdown("Bin width (ft)", BIN_WIDTHS,
                                           initial_value=f"{s.bin_ft:.0f}")
            self.wind_reset = gui.add_button("Reset", hint="Back to the default wind settings")
            self.wind_status = gui.add_markdown(self._wind_status())
            bins = self.wind.bins.altitude_ft if self.wind is not None else s.bins.altitude_ft
            self.wind_panel = WindPanel(gui, bins)
            with gui.add_folder("Consistency", expand_by_default=True):
                self.noise_tools.build_wind(gui)
        for h in (self.alpha, self.q, self.r_alt, self.bin_ft):
            h.on_update(self._safe(lambda _: self.on_wind_control()))
        self.wind_reset.on_click(self._safe(lambda _: self.reset_wind()))
        self.wind_panel.bin.on_update(self._safe(lambda _: self._on_bin()))

        self.mass_available = app.target is not None
        with tabs.add_tab("Mass"):
            self.mass_status = gui.add_markdown(self._mass_status())
            self.noise = gui.add_dropdown("Noise model", NOISE_CHOICES, initial_value="auto",
                                          hint="Σn of Sun et al. eq. 28, or from NACp/NACv")
            options = tuple(sorted({*PARTICLES, str(app.particles)}, key=int))
            self.particles = gui.add_dropdown("Particles", options,
                                              initial_value=str(app.particles))
            self.kernel_kind = gui.add_dropdown(
                "Kernel", KERNELS, initial_value="liu-west",
                hint="liu-west: shrinkage kernel keeping the cloud's spread (default); paper: "
                     "the random walk of eq. 40")
            self.kernel = gui.add_slider("Kernel σ (kg)", 0.0, 1000.0, 10.0, 0.0,
                                         hint="σ of the mass kernel, eq. 40 (paper kernel); "
                                              "0: the paper's 0.4 % of MTOW − OEW")
            self.resampling = gui.add_dropdown("Resampling", tuple(RESAMPLERS),
                                               initial_value="residual")
            self.seed = gui.add_number("Seed", 0, min=0, max=2**31 - 1, step=1)
            self.mass_reset = gui.add_button("Reset", hint="Back to the default mass settings")
            self.follow = gui.add_checkbox("Follow time", True,
                                           hint="Show the step of the current time; off: the "
                                                "latest step computed")
            self.goto_climb = gui.add_button("Go to the target's climb")
            self.progress = gui.add_progress_bar(0.0, animated=False)
            if self.mass_available:
                self.mass_panel = MassPanel(gui, self.client.scene)
                with gui.add_folder("Evidence and coverage", expand_by_default=True):
                    self.noise_tools.build_mass(gui)
        for h in (self.noise, self.particles, self.kernel_kind, self.kernel, self.resampling,
                  self.seed):
            h.on_update(self._safe(lambda _: self.restart_mass()))
        self.mass_reset.on_click(self._safe(lambda _: self.reset_mass()))
        self.goto_climb.on_click(self._safe(lambda _: self._goto_climb()))
        self.follow.on_update(self._safe(lambda _: self.show_mass()))
        for h in (self.noise, self.particles, self.kernel_kind, self.kernel, self.resampling,
                  self.seed, self.mass_reset, self.follow, self.goto_climb, self.progress):
            h.disabled = not self.mass_available

        with tabs.add_tab("Compare"):
            self.noise_tools.build_compare(gui)

        with tabs.add_tab("Learn"):
            stages = [f"wind: {s}" for s in WIND_STAGES]
            if self.mass_available:
                stages += [f"mass: {s}" for s in MASS_STAGES]
            stages.append(CONSISTENCY_STAGE)
            self.stage = gui.add_dropdown("Stage", tuple(stages), initial_value=stages[0])
            self.learn = gui.add_markdown("")
            with gui.add_folder("Predict, then reveal", expand_by_default=True):
                self.questions = wind_questions() + (mass_questions() if self.mass_available
                                                     else []) + self.noise_tools.questions()
                labels = tuple(f"{i + 1}. {q.prompt[:48]}" for i, q in
                               enumerate(self.questions))
                self.question = gui.add_dropdown("Question", labels, initial_value=labels[0])
                self.question_text = gui.add_markdown("")
                self.answer = gui.add_dropdown("Your answer", ("?",), initial_value="?")
                self.reveal = gui.add_button("Reveal", hint="Check your prediction")
                self.feedback = gui.add_markdown("")
        self.stage.on_update(self._safe(lambda _: self.show_lesson()))
        self.question.on_update(self._safe(lambda _: self.show_question()))
        self.reveal.on_click(self._safe(lambda _: self.reveal_answer()))
        self.show_question()

        with tabs.add_tab("Export"):
            self.csv_button = gui.add_button("Estimates (CSV)")
            self.json_button = gui.add_button("Estimates (JSON)")
            self.shot_button = gui.add_button("Screenshot (PNG)")
            self.rec_button = gui.add_button("Scene recording (.viser)")
        self.csv_button.on_click(self._safe(lambda _: self._download_export(export_csv, "csv")))
        self.json_button.on_click(self._safe(lambda _: self._download_export(export_json,
                                                                             "json")))
        self.shot_button.on_click(self._safe(lambda _: self._screenshot()))
        self.rec_button.on_click(self._safe(lambda _: self._recording()))

    def _initial_time(self) -> int:
        seg = self._target_segment()
        if seg is not None:
            return int(np.clip(seg[0] - self.app.t_start + 20, 0, self.app.duration_s))
        return self.app.duration_s // 2

    # --- safety -------------------------------------------------------------------------------

    def _safe(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        """A callback that reports its error to this tab instead of raising in viser's pool."""

        def run(event: Any) -> None:
            try:
                fn(event)
            except Exception as exc:
                log.warning("callback failed: %s\n%s", exc, traceback.format_exc())
                self.notify("Not applied", str(exc), error=True)

        return run

    def notify(self, title: str, body: str, error: bool = False) -> None:
        try:
            self.client.add_notification(title, body, auto_close_seconds=6.0,
                                         color="red" if error else "blue")
        except Exception:
            log.debug("notification not sent", exc_info=True)

    # --- wind ---------------------------------------------------------------------------------

    def _settings_from_gui(self) -> WindSettings:
        """The handles' values as settings; ValueError when one is outside its control.

        A browser can send any value, so each is checked against the widget's own range or
        options (a forged bin width of 1 ft would make the filter's matrices huge).
        """
        values = {"α": self.alpha, "Q": self.q, "R_alt": self.r_alt}
        for name, h in values.items():
            v = float(h.value)
            if not h.min <= v <= h.max:
                raise ValueError(f"{name} = {h.value} is outside {h.min}..{h.max}")
        if str(self.bin_ft.value) not in BIN_WIDTHS:
            raise ValueError(f"bin width {self.bin_ft.value} is not one of {BIN_WIDTHS}")
        new = dataclasses.replace(self.settings, alpha=float(self.alpha.value),
                                  q=float(self.q.value), r_alt=float(self.r_alt.value),
                                  bin_ft=float(self.bin_ft.value))
        _ = new.speed_params, new.direction_params  # validates α, Q, R_alt
        return new

    def on_wind_control(self) -> None:
        with self.lock:
            try:
                new = self._settings_from_gui()
            except ValueError as exc:
                self._show_gui_settings(self.settings)
                raise ValueError(f"wind settings: {exc}") from None
            if new == self.settings and self.wind is not None:
                return  # coalesced: an earlier callback already ran with these values
            old = self.settings
            self.settings = new
            try:
                self._rerun_wind()
            except Exception:
                self.settings = old
                self._show_gui_settings(old)
                self._rerun_wind()
                raise
            if self.wind is not None:
                if new.bin_ft != old.bin_ft:
                    self.wind_panel.set_estimate(self.wind)
                self.redraw_time()
                if new.bin_ft == old.bin_ft:
                    self.wind_panel.set_estimate(self.wind)
            self.wind_status.content = self._wind_status()
            self.noise_tools.wind_changed(self.wind, self.settings, self.now)

    def apply_wind_settings(self, settings: WindSettings) -> None:
        """Run the wind filter with ``settings`` (e.g. tuned) and move the sliders there."""
        with self.lock:
            for h, v in ((self.alpha, settings.alpha), (self.q, settings.q),
                         (self.r_alt, settings.r_alt)):
                _fit_slider(h, v)
            self.settings = dataclasses.replace(settings, bin_ft=self.settings.bin_ft)
            self._rerun_wind()
            self._show_gui_settings(self.settings)  # their callbacks find nothing to do
            if self.wind is not None:
                self.wind_panel.set_estimate(self.wind)
                self.redraw_time()
            self.wind_status.content = self._wind_status()
            self.noise_tools.wind_changed(self.wind, self.settings, self.now)

    def _current_settings(self) -> tuple[Any, WindSettings, dict | None]:
        """The wind estimate, wind settings and mass settings now (None: no mass filter)."""
        with self.lock:
            mass = self.mass_settings() if self.mass_available else None
            return self.wind, self.settings, mass

    def _show_gui_settings(self, s: WindSettings) -> None:
        """Put the handles back to ``s`` (their callbacks then find nothing to do)."""
        self.alpha.value, self.q.value, self.r_alt.value = s.alpha, s.q, s.r_alt
        self.bin_ft.value = f"{s.bin_ft:.0f}"

    def _rerun_wind(self, notify: bool = True) -> None:
        t0 = time.perf_counter()
        try:
            self.wind = estimate_wind(self.app.flight, self.settings, self.app.own,
                                      observations=self.app.observations,
                                      d_nm=self.app.d_nm)
            self.wind_error = ""
        except ValueError as exc:
            self.wind, self.wind_error = None, str(exc)
        self.wind_seconds = time.perf_counter() - t0

    def reset_wind(self) -> None:
        with self.lock:
            self._show_gui_settings(WindSettings())
            self.on_wind_control()

    def _on_bin(self) -> None:
        with self.lock:
            if self.wind is not None:
                self.wind_panel.show_fig12(self.wind)

    def _wind_status(self) -> str:
        if self.wind is None:
            return f"**Wind filter not run:** {self.wind_error}"
        w = self.wind
        return (f"{len(w.observations):,} reports of {len(set(w.observations.icao24))} aircraft "
                f"over {w.n_steps:,} s; own track: {w.own.label}; rerun in "
                f"{1000 * getattr(self, 'wind_seconds', 0):.0f} ms")

    # --- time ---------------------------------------------------------------------------------

    @property
    def now(self) -> float:
        """Current time (unix s)."""
        return self.app.t_start + float(self.time_s)

    def _on_time(self) -> None:
        with self.lock:
            self.time_s = int(self.time_slider.value)
            self.redraw_time()

    def _truth_at(self, t: float) -> WindTruth | None:
        table = self.app.wind_truth
        if table is None:
            return None
        speed, direction = table.at(t)
        keep = table.alt_ft <= self.settings.top_ft  # the plot's altitude range
        return WindTruth(table.alt_ft[keep], speed[keep], direction[keep])

    def redraw_time(self) -> None:
        with self.lock:
            t = self.now
            with self.client.atomic():
                n = self.terminal.show_traffic(self.app.traffic.at(t))
                self.terminal.show_wind(self.wind, t)
            if self.wind is not None:
                self.wind_panel.show(self.wind, t, self._truth_at(t))
            stamp = datetime.fromtimestamp(t, UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
            self.clock.content = f"**{stamp}** · +{self.time_s} s · {n} aircraft in the air"
            self.show_mass()
            self.noise_tools.time_changed(self.wind, t)
            self.show_lesson()
            self.redraws += 1

    def step(self, ds: int) -> None:
        with self.lock:
            self.time_slider.value = int(np.clip(self.time_s + ds, 0, self.app.duration_s))

    def toggle_play(self) -> None:
        with self.lock:
            self.playing = not self.playing
            self.play_button.label = "Pause" if self.playing else "Play"

    def _on_speed(self) -> None:
        with self.lock:
            self.speed = SPEEDS[self.speed_dd.value]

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
                with self.lock:
                    if self.time_s >= self.app.duration_s:
                        self.toggle_play()
                        continue
                    self.step(ds)
            except Exception:
                log.debug("playback step failed", exc_info=True)

    # --- mass ---------------------------------------------------------------------------------

    def _target_segment(self) -> tuple[float, float] | None:
        with self.lock:
            if self.mass_segment is not None or self.app.target is None:
                return self.mass_segment
        try:
            seg = climb_segment(self.app.flight, self.app.target)
        except Exception:  # no usable climb: nothing to go to
            return None
        with self.lock:
            self.mass_segment = self.mass_segment or (seg.t0, seg.t1)
            return self.mass_segment

    def mass_settings(self) -> dict:
        """The mass controls' values; ValueError when one is not among the widget's choices."""
        for h in (self.noise, self.particles, self.kernel_kind, self.resampling):
            if str(h.value) not in h.options:
                raise ValueError(f"{h.label} = {h.value!r} is not one of {', '.join(h.options)}")
        for h in (self.kernel, self.seed):
            if not h.min <= float(h.value) <= h.max:
                raise ValueError(f"{h.label} = {h.value} is outside {h.min}..{h.max}")
        return {"noise_model": str(self.noise.value), "particles": int(self.particles.value),
                "kernel": str(self.kernel_kind.value),
                "sigma_kernel_m": float(self.kernel.value) or None,
                "resampling": str(self.resampling.value), "seed": int(self.seed.value)}

    def restart_mass(self) -> None:
        """Start the particle filter from the start (same seed) in the background."""
        if not self.mass_available:
            return
        with self.lock:
            settings = self.mass_settings()  # a bad value stops here: the last run stays
            self.mass_generation += 1
            gen = self.mass_generation
            self.mass_snapshots = []
            self.mass_error = ""
            wind = self.wind
            self.progress.value = 0.0
            self.mass_status.content = "**Running the particle filter…**"
            self.noise_tools.mass_started(settings)
        th = threading.Thread(target=self._mass_worker, args=(gen, settings, wind),
                              daemon=True, name=f"mass-{self.client.client_id}-{gen}")
        self.mass_thread = th
        th.start()

    def _mass_worker(self, gen: int, settings: dict, wind: WindEstimate | None) -> None:
        try:
            run = prepare_mass_run(
                self.app.flight, target=self.app.target, aircraft=self.app.aircraft,
                particles=settings["particles"], noise_model=settings["noise_model"],
                resampling=settings["resampling"], kernel=settings["kernel"],
                wind_profile=wind, sigma_kernel_m=settings["sigma_kernel_m"])
            if run.settings.noise_model == EVIDENCE:  # n1–n4 first, then the best is played
                run = self.noise_tools.choose_model(
                    run, lambda: gen == self.mass_generation,
                    lambda k, n: setattr(self.progress, "value", 100.0 * k / max(n, 1)))
            seg, params = run.segment, run.params
            truth = None
            if seg.truth_mass_kg is not None or seg.truth_eta is not None:
                truth = {"mass_kg": seg.truth_mass_kg, "eta": seg.truth_eta}
            with self.lock:
                if gen != self.mass_generation:
                    return
                self.mass_truth, self.mass_segment = truth, (seg.t0, seg.t1)
                self.mass_params = params
            obs = seg.observations
            last_ui = 0.0
            for snap in run_mass_filter(obs, params, settings["seed"]):
                if gen != self.mass_generation or self.closed.is_set():
                    return
                with self.lock:
                    if gen != self.mass_generation:
                        return
                    self.mass_snapshots.append(snap)
                    now = time.perf_counter()
                    if now - last_ui > 0.25 or len(self.mass_snapshots) == len(obs):
                        last_ui = now
                        self.progress.value = 100.0 * len(self.mass_snapshots) / len(obs)
                        if self.mass_panel is not None:
                            self.mass_panel.progress(len(self.mass_snapshots), len(obs))
                        self.mass_status.content = self._mass_status()
                        self.show_mass()
        except Exception as exc:
            log.warning("mass filter failed: %s", exc)
            with self.lock:
                if gen == self.mass_generation:
                    self.mass_error = str(exc)
                    self.mass_status.content = self._mass_status()
                    self.progress.value = 0.0
            return
        with self.lock:
            if gen == self.mass_generation:
                self.progress.value = 100.0
                self.mass_status.content = self._mass_status()
                self.show_mass()
            snaps = list(self.mass_snapshots)
        try:
            self.noise_tools.mass_finished(run, snaps, lambda: gen == self.mass_generation)
        except Exception as exc:
            log.warning("evidence of n1-n4 failed: %s", exc)

    def mass_upto(self) -> int:
        snaps = self.mass_snapshots
        if not snaps:
            return -1
        if not self.follow.value:
            return len(snaps) - 1
        t = self.now
        times = np.array([s.t for s in snaps])
        return int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(snaps) - 1))

    def show_mass(self) -> None:
        with self.lock:
            if self.mass_panel is None or not self.mass_snapshots:
                return
            try:
                self.mass_panel.show(self.mass_snapshots, self.mass_upto(), self.mass_truth)
                self.noise_tools.mass_shown(self.mass_snapshots, self.mass_upto())
            except Exception:
                log.exception("mass panel failed")

    def reset_mass(self) -> None:
        with self.lock:
            self.noise.value, self.particles.value = "auto", str(self.app.particles)
            self.kernel_kind.value, self.kernel.value = "liu-west", 0.0
            self.resampling.value, self.seed.value = "residual", 0
            self.restart_mass()

    def _goto_climb(self) -> None:
        seg = self._target_segment()
        if seg is not None:
            self.time_slider.value = int(np.clip(seg[0] - self.app.t_start, 0,
                                                 self.app.duration_s))

    def _mass_status(self) -> str:
        app = self.app
        if app.target is None:
            return f"**Mass filter not available:** {app.mass_note}"
        if self.mass_error:
            return f"**Mass filter not run:** {self.mass_error}"
        n = len(self.mass_snapshots)
        if not n:
            return f"Target **{app.target}**: starting…"
        s = self.mass_snapshots[-1]
        return (f"Target **{app.target}**: step {n}, m = {s.mass_mean_kg:,.0f} ± "
                f"{s.mass_std_kg:,.0f} kg, η = {s.eta_mean:.3f} ± {s.eta_std:.3f}, "
                f"ESS {s.ess:,.0f} of {s.n:,}")

    # --- tutor --------------------------------------------------------------------------------

    def wind_snapshot(self) -> Any:
        """The speed (or east) filter's snapshot of the last second with data up to now."""
        if self.wind is None:
            return None
        key = "speed" if "speed" in self.wind.runs else "east"
        run = self.wind.runs[key]
        k = int(np.clip(np.floor(self.now - self.wind.t0), 0, self.wind.n_steps - 1))
        s = int(np.searchsorted(run.k_steps, k, side="right")) - 1
        return run.snapshot(int(run.k_steps[max(s, 0)]))

    def _question_index(self) -> int:
        return int(str(self.question.value).split(".", 1)[0]) - 1

    def show_question(self) -> None:
        """Show the chosen question and its choices; the answer stays hidden until Reveal."""
        with self.lock:
            q = self.questions[self._question_index()]
            self.question_text.content = f"**{q.prompt}**"
            choices = tuple(f"{chr(65 + i)}. {c}" for i, c in enumerate(q.choices))
            self.answer.options = ("?", *choices)
            self.answer.value = "?"
            self.feedback.content = ""

    def reveal_answer(self) -> None:
        with self.lock:
            q = self.questions[self._question_index()]
            picked = str(self.answer.value)
            index = None if picked == "?" else ord(picked[0]) - 65
            self.feedback.content = q.reveal(index)

    def show_lesson(self) -> None:
        with self.lock:
            self._show_lesson()

    def _show_lesson(self) -> None:
        stage = str(self.stage.value)
        try:
            if stage == CONSISTENCY_STAGE:
                upto = self.mass_upto()
                params = getattr(self, "mass_params", None)
                self.learn.content = self.noise_tools.lesson(
                    self.wind, self.now, self.mass_snapshots, upto,
                    None if params is None else params.noise.name)
            elif stage.startswith("wind: ") and self.wind is not None:
                self.learn.content = wind_lesson(self.wind_snapshot(), self.wind,
                                                 stage[len("wind: "):])
            elif stage.startswith("mass: "):
                upto = self.mass_upto()
                snap = self.mass_snapshots[upto] if upto >= 0 else None
                self.learn.content = (mass_lesson(snap, stage[len("mass: "):],
                                                  getattr(self, "mass_params", None))
                                      if snap is not None else "The particle filter has not "
                                      "produced a step yet.")
        except Exception as exc:
            log.exception("lesson failed")
            self.learn.content = f"(lesson not available: {exc})"

    # --- export -------------------------------------------------------------------------------

    def state(self) -> SessionState:
        with self.lock:
            return SessionState(
                flight=self.app.flight, wind=self.wind, wind_settings=self.settings,
                time_s=self.now, mass_snapshots=list(self.mass_snapshots),
                mass_settings=self.mass_settings(), mass_truth=self.mass_truth,
                target=self.app.target)

    def _download_export(self, fn: Callable[[SessionState], bytes], ext: str) -> None:
        self.client.send_file_download(f"viz-app-estimates.{ext}", fn(self.state()))

    def _screenshot(self) -> None:
        import io

        from PIL import Image

        img = self.client.get_render(height=720, width=1280, transport_format="png")
        buf = io.BytesIO()
        Image.fromarray(img).save(buf, format="PNG")
        self.client.send_file_download("viz-app-screenshot.png", buf.getvalue())

    def recording(self, frames: int = 30) -> bytes:
        """This tab's scene as a .viser file (scene only, no GUI): the terminal area, then
        ``frames`` frames of playback from the current time at the current speed.

        viser 1.1 serializes only the server-wide scene, but each tab draws into its own
        ``client.scene``: the tab's messages are recorded while its scene is drawn again.
        """
        conn = self.client._websock_connection
        serializer = conn.get_message_serializer(
            filter=lambda message: message.include_in_scene_serialization)
        dt = 1.0 / FPS
        try:
            with self.lock:
                self.terminal.draw_static()
                for i in range(frames):
                    t = self.now + i * self.speed * dt
                    self.terminal.show_traffic(self.app.traffic.at(t))
                    self.terminal.show_wind(self.wind, t)
                    serializer.insert_sleep(dt)
        finally:
            data = serializer.serialize()
            self.redraw_time()  # the tab's own scene back at its current time
        return data

    def _recording(self) -> None:
        self.client.send_file_download("viz-app-scene.viser", self.recording())

    def close(self) -> None:
        self.closed.set()
        self.noise_tools.close()
        with self.lock:
            self.mass_generation += 1
