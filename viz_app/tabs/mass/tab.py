"""The Mass tab: its settings, the background runner, and the panel that draws the runs.

:class:`MassTab` owns the tab's :class:`MassSettings`. A mass control (noise model, particles,
kernel, kernel σ, resampling, seed) restarts the particle filter once with the settings read
from all the controls; Reset applies the defaults (the server's particle count) in one start.
A refused value (a browser can send anything) is put back in its control at once and the last
run stays. Without a target every control is disabled and the status says why.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import viser

from core.mass import (
    CLIMB,
    MassSettings,
    MassSnapshot,
    SegmentPosterior,
    climb_segment,
    collapse_of,
    file_type,
    misfit_of,
    separation_of,
    utc_clock,
    warning_of,
)
from core.wind import WindEstimate
from viz_app.shared.app_data import AppData
from viz_app.shared.guard import Guard
from viz_app.tabs.mass.choice import MassChoice, initial_type
from viz_app.tabs.mass.climb import ClimbPanel
from viz_app.tabs.mass.controls import MassControls
from viz_app.tabs.mass.panel import MassPanel
from viz_app.tabs.mass.runner import MassRunner

log = logging.getLogger("viz_app")


class MassTab:
    """Settings, runner, controls and panel of the particle filter of one tab."""

    def __init__(self, app: AppData, gui: viser.GuiApi, scene: viser.SceneApi, guard: Guard,
                 wind: Callable[[], WindEstimate | None], now: Callable[[], float],
                 on_step: Callable[[], None], seek: Callable[[float], None],
                 name: str = "mass", on_target: Callable[[str | None], None] | None = None
                 ) -> None:
        self.app, self.guard = app, guard
        self._on_target = on_target  # the scene highlights the new target
        self._wind, self._now, self._on_step, self._seek = wind, now, on_step, seek
        self.defaults = MassSettings(particles=app.particles)
        self.settings = self.defaults
        self.runner = MassRunner(app, guard.lock, self._on_run, name=name)
        self.runner.aircraft = initial_type(app.flight, app.target, app.aircraft)
        self._climb_note = self._climb_problem(app.target)  # why the target cannot be run
        self.choice = MassChoice(app.flight, gui, guard, app.target, self.runner.aircraft,
                                 self.choose)
        self.controls = c = MassControls.build(gui, self.settings)
        self.panel = MassPanel(gui, scene)
        # the cloud first, under the run's status and above the settings
        first = float(c.noise.order)
        first_part: tuple[Any, ...] = (self.panel.cloud_plot, self.panel.autoscale,
                                       self.panel.show_posterior, self.panel.status,
                                       self.panel.progress_bar)
        for k, h in enumerate(first_part):
            h.order = first - 0.5 + 0.05 * k
        self.climb = ClimbPanel(gui)
        for h in c.inputs:
            h.on_update(guard.callback(self.on_control))
        c.reset.on_click(guard.callback(self.reset))
        c.goto_climb.on_click(guard.callback(self.goto_climb))
        c.follow.on_update(guard.callback(self.show))
        self.panel.show_posterior.on_update(guard.callback(self.on_posterior_box))
        self.climb.show_climb.on_update(guard.callback(self.on_climb_box))
        self._enable()

    @property
    def available(self) -> bool:
        """A target and a type: the filter can run."""
        return self.reason() == ""

    def reason(self) -> str:
        """Why the filter cannot run now ("" when it can)."""
        r = self.runner
        if r.target is None:
            return (f"{self.app.mass_note}. Pick one under *Target aircraft* or click an "
                    "aircraft in the scene." if self.app.mass_note else
                    "Pick an aircraft under *Target aircraft* or click one in the scene.")
        if self._climb_note:
            return (f"{self._climb_note}: pick another aircraft under *Target aircraft* or "
                    "in the scene.")
        if r.aircraft is None:
            code = file_type(self.app.flight, r.target)
            if code is not None:
                return (f"the file gives {r.target} the type {code}, for which openap has no "
                        "complete performance model: pick a close type under *Aircraft type*.")
            return (f"the file does not give the type of {r.target}: pick it under "
                    "*Aircraft type*.")
        return ""

    def _enable(self) -> None:
        """Controls on or off (with the reason in the status) for the current choice; the
        plots hidden while the filter waits (empty axes would only puzzle)."""
        self.controls.disable(not self.available, self.settings.kernel)
        self.controls.status.content = self.status()
        p = self.panel
        for h in (p.cloud_plot, p.autoscale, p.show_posterior, p.mass_plot, p.eta_plot,
                  p.ess_plot):
            h.visible = self.available

    def choose(self, target: str | None, aircraft: str | None) -> None:
        """The user picked a target or a type: run on them (once both are known)."""
        with self.guard.lock:
            r = self.runner
            if (target, aircraft) == (r.target, r.aircraft) and r.generation:
                return
            r.choose(target, aircraft)
            self._climb_note = self._climb_problem(target)
            if self._on_target is not None:
                self._on_target(target)
            self._enable()
            self.restart()

    def _climb_problem(self, target: str | None) -> str:
        """Why ``target`` has no climb the filter can run on ("" when it has one)."""
        if target is None or self.runner.target_segment() is not None:
            return ""
        try:
            climb_segment(self.app.flight, target)
        except Exception as exc:
            return str(exc).rstrip(".")
        return ""

    def pick(self, icao24: str) -> None:
        """An aircraft clicked in the scene becomes the target: the dropdown follows (and its
        callback reruns the filter, with the file's type of that aircraft when known)."""
        with self.guard.lock:
            label = self.choice.label(icao24)
            if label is None or icao24 == self.runner.target:
                return
            self.choice.target.value = label

    # --- runs ---------------------------------------------------------------------------------

    def on_control(self) -> None:
        """A control changed: read them all, restart once if the settings differ."""
        with self.guard.lock:
            new = self.guard.read_or_revert(self.controls, self.settings, "mass settings")
            self.apply(new)
            if self.controls.kernel_sigma.value != (new.sigma_kernel_mass_kg or 0.0):
                with self.guard.writing():  # a σ the kernel ignores goes back
                    self.controls.show(self.settings)

    def reset(self) -> None:
        """The default settings, in the handles and in one start."""
        with self.guard.writing():
            self.controls.show(self.defaults)
        self.apply(self.defaults)

    def apply(self, new: MassSettings) -> None:
        """Restart with ``new``; nothing when a run with these settings has gone well."""
        with self.guard.lock:
            if new == self.settings and self.runner.generation and not self.runner.error:
                return
            self.settings = new
            self._enable()
            self.restart()

    def restart(self) -> None:
        """Start the particle filter from the start with the current settings and wind."""
        if not self.available:
            return
        with self.guard.lock:
            self.runner.start(self.settings, self._wind())
            self.controls.progress.value = 0.0
            self.controls.status.content = "**Running the particle filter…**"

    def close(self) -> None:
        self.runner.close()

    def _on_run(self) -> None:
        """The runner's news (under the lock): progress, status and the step shown."""
        r, c = self.runner, self.controls
        if r.params is not None:
            self.panel.set_limits(r.params.perf.oew_kg, r.params.perf.mtow_kg)
        if r.segment is not None:
            self.panel.set_span(r.segment[1] - r.segment[0])
        if r.error:
            c.progress.value = 0.0
        else:
            c.progress.value = 100.0 * len(r.snapshots) / max(r.total, 1)
            if self.panel is not None:
                self.panel.progress(len(r.snapshots), r.total)
        r.want_posterior()  # once the run is done: the cloud's check, and the separation note
        if r.climb_may_answer():  # core.mass.answer: the whole climb, where its pieces agree
            r.want_climb()
        c.status.content = self.status()
        self.panel.set_posterior(r.posterior, r.posterior_note, self._answer())
        self.on_climb_box()
        self.show()
        self._on_step()

    def on_posterior_box(self) -> None:
        """The segment posterior ticked or not: redraw (``_on_run`` asks for it once the run
        is done, ticked or not)."""
        with self.guard.lock:
            self.panel.set_posterior(self.runner.posterior, self.runner.posterior_note,
                                     self._answer())
            self.show()

    def on_climb_box(self) -> None:
        """The whole climb's ridges ticked or not: compute them once the run is done, draw."""
        with self.guard.lock:
            r = self.runner
            if self.climb.show_climb.value:
                r.want_climb()
            truth = (r.truth or {}).get("eta")
            self.climb.show(r.climb, r.climb_note or ("" if r.done else "once the run is done"),
                            truth)

    # --- views --------------------------------------------------------------------------------

    def step_shown(self) -> int:
        """Index of the snapshot shown now (-1: none yet)."""
        return self.runner.step_at(self._now(), bool(self.controls.follow.value))

    def snapshot_shown(self) -> MassSnapshot | None:
        i = self.step_shown()
        return self.runner.snapshots[i] if i >= 0 else None

    def show(self) -> None:
        """The panel at the step of the current time."""
        with self.guard.lock:
            if self.panel is None or not self.runner.snapshots:
                return
            try:
                self.panel.show(self.runner.snapshots, self.step_shown(), self.runner.truth)
            except Exception:
                log.exception("mass panel failed")

    def goto_climb(self) -> None:
        seg = self.runner.target_segment()
        if seg is not None:
            self._seek(seg[0] - self.app.t_start)

    def _answer_words(self) -> str:
        """Which posterior answers, a few words (``core.mass.answer``): where the whole climb's
        pieces disagree, or while it is computed, the segment posterior (its words fit one
        line at 1366×768 beside the answer; the box below draws the pieces' ridges)."""
        climb = self.runner.climb
        if self.runner.answered_by() == CLIMB and climb is not None:
            return f"whole climb at {utc_clock(climb.t_ref)} UTC: {len(climb.pieces)} pieces agree"
        return "segment posterior"

    def _answer(self) -> tuple[SegmentPosterior, str] | None:
        """The posterior that answers and its words for the cloud (None: the filter does)."""
        p = self.runner.answer()
        words = "whole climb" if self.runner.answered_by() == CLIMB else "segment posterior"
        return None if p is None else (p, words)

    def status(self) -> str:
        r = self.runner
        if self.reason():
            return f"**Mass filter waits:** {self.reason()}"
        if r.error:
            return f"**Mass filter not run:** {r.error}"
        n = len(r.snapshots)
        if not n:
            return f"Target **{r.target}** ({r.aircraft}): starting…"
        s = r.snapshots[-1]
        seg = (f"  \n{r.run.segment_choice.capitalize()} segment: {r.run.segment_reason}"
               if r.run is not None and r.run.segment_reason else "")
        note = warning_of(collapse_of([x.ess for x in r.snapshots], s.n),  # so far, while running
                          misfit_of([x.consistency for x in r.snapshots]), short=True)
        seg += f"  \n**Warning, {note}.**" if note else ""
        if not note and r.posterior is not None and r.segment is not None \
                and r.answered_by() != CLIMB:  # the one segment's ridge is not the answer's
            sep = separation_of(r.posterior, r.segment[1] - r.segment[0])
            apart = sep.short() if sep is not None else ""
            seg += f"  \n**Note:** {apart}." if apart else ""
        failed = r.answer_failed()
        seg += f"  \n**Note:** {failed}: the particle filter answers." if failed else ""
        p = r.answer()  # core.mass.answer: a posterior where no lift-off is seen
        if p is not None:  # short lines: the Mass tab's first plot stays above the fold
            return (f"**Answer: m = {p.mass_kg:,.0f} ± {p.mass_std_kg:,.0f} kg, η = "
                    f"{p.eta_mean:.3f}** ({self._answer_words()})  \nParticle filter (the "
                    f"cloud): {s.mass_mean_kg:,.0f} ± {s.mass_std_kg:,.0f} kg, ESS "
                    f"{s.ess:,.0f} of {s.n:,}{seg}")
        return (f"Target **{r.target}** ({r.aircraft}): step {n - 1}, m = "
                f"{s.mass_mean_kg:,.0f} ± {s.mass_std_kg:,.0f} kg, η = {s.eta_mean:.3f} ± "
                f"{s.eta_std:.3f}, ESS {s.ess:,.0f} of {s.n:,}{seg}")
