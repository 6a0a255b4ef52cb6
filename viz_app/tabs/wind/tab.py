"""The Wind tab: its settings, the wind estimate they give, and the panel that draws it.

:class:`WindTab` owns the tab's :class:`WindSettings` and :class:`WindEstimate`. A wind control
(α, Q, R_alt, bin width) reruns the wind filter over the whole file with the other settings
unchanged, synchronously (≈0.15 s on the Schiphol hour), then the tab redraws; Reset applies
the defaults in one rerun. A callback that finds the settings unchanged does nothing, so quick
changes coalesce. :attr:`WindTab.reruns` counts the filter runs (tests).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable

import numpy as np
import viser

from core.wind import WindEstimate, WindSettings, WindSnapshot, estimate_wind
from viz_app.shared.app_data import AppData
from viz_app.shared.guard import Guard, Refused, check_range
from viz_app.tabs.wind.controls import WindControls
from viz_app.tabs.wind.panel import WindPanel, WindTruth


class WindTab:
    """Settings, estimate, controls and panel of the wind filter of one tab."""

    def __init__(self, app: AppData, gui: viser.GuiApi, guard: Guard,
                 on_change: Callable[[], None]) -> None:
        self.app, self.guard, self.on_change = app, guard, on_change
        self.settings = app.wind_defaults
        self.estimate: WindEstimate | None = None
        self.error = ""
        self.seconds = 0.0  # how long the last run took
        self.reruns = 0  # filter runs so far (the first included)
        self._run()
        self.controls = WindControls.build(gui, self.settings)
        bins = (self.estimate.bins if self.estimate is not None else self.settings.bins)
        self.panel = WindPanel(gui, bins.altitude_ft, app.t_start, app.duration_s)
        self.panel.profile.order = self.controls.alpha.order - 0.5  # the tab's first plot first
        c = self.controls
        for h in c.inputs:
            h.on_update(guard.callback(self.on_control))
        for name, (slider, *_) in c.logs().items():
            slider.on_update(guard.callback(functools.partial(self.on_log_slider, name)))
        c.reset.on_click(guard.callback(self.reset))
        self.panel.bin.on_update(guard.callback(self._on_bin))
        c.status.content = self.status()
        if self.estimate is not None:
            with guard.writing():
                self.panel.set_estimate(self.estimate)

    # --- runs ---------------------------------------------------------------------------------

    def _run(self) -> None:
        t0 = time.perf_counter()
        self.reruns += 1
        try:
            settings = self.settings
            self.estimate = self.app.cache.wind(settings, lambda: estimate_wind(
                self.app.flight, settings, self.app.own, observations=self.app.observations,
                d_nm=self.app.d_nm))
            self.error = ""
        except ValueError as exc:
            self.estimate, self.error = None, str(exc)
        self.seconds = time.perf_counter() - t0

    def on_control(self) -> None:
        """A control changed: read them all, rerun once if the settings differ."""
        with self.guard.lock:
            new = self.guard.read_or_revert(self.controls, self.settings, "wind settings")
            self.apply(new)

    def on_log_slider(self, name: str) -> None:
        """A log₁₀ slider moved: its box to its value, then as any control."""
        with self.guard.lock:
            try:
                check_range(name, self.controls.logs()[name][0])
            except ValueError as exc:  # a forged value: put the slider back
                with self.guard.writing():
                    self.controls.show(self.settings)
                raise Refused(f"wind settings: {exc}") from None
            with self.guard.writing():
                self.controls.follow_log(name)
            self.on_control()

    def reset(self) -> None:
        """The defaults for the file's kind of report, in the handles and in one rerun."""
        with self.guard.writing():
            self.controls.show(self.app.wind_defaults)
        self.apply(self.app.wind_defaults)

    def apply(self, new: WindSettings) -> None:
        """Rerun with ``new`` (nothing when it is what the estimate has) and redraw."""
        with self.guard.lock:
            if new == self.settings and self.estimate is not None:
                return  # coalesced: an earlier callback already ran with these values
            old, self.settings = self.settings, new
            try:
                self._run()
            except Exception:
                self.settings = old
                with self.guard.writing():
                    self.controls.show(old)
                self._run()
                raise
            if self.estimate is not None:
                with self.guard.writing():
                    self.controls.follow_box(new)  # the log sliders follow typed values
                    if new.bin_ft != old.bin_ft:  # the bin choices of Fig. 12 first
                        self.panel.set_estimate(self.estimate)
                    self.on_change()
                    if new.bin_ft == old.bin_ft:
                        self.panel.set_estimate(self.estimate)
            self.controls.status.content = self.status()

    def _on_bin(self) -> None:
        if self.estimate is not None:
            self.panel.show_fig12(self.estimate)

    # --- views --------------------------------------------------------------------------------

    def truth_at(self, t: float) -> WindTruth | None:
        """The file's known profile at ``t`` (unix s) up to the plot's top, if it has one."""
        table = self.app.wind_truth
        if table is None:
            return None
        speed, direction = table.at(t)
        keep = table.alt_ft <= self.settings.top_ft
        return WindTruth(table.alt_ft[keep], speed[keep], direction[keep])

    def show(self, t: float) -> None:
        """The profile plot at ``t`` (unix s)."""
        if self.estimate is not None:
            self.panel.show(self.estimate, t, self.truth_at(t))

    def snapshot(self, t: float) -> WindSnapshot | None:
        """The speed (or east) filter's snapshot of the second of ``t`` (one without reports
        has no C, K or e: the lesson says so, rather than showing an earlier second)."""
        est = self.estimate
        if est is None:
            return None
        run = est.runs["speed" if "speed" in est.runs else "east"]
        return run.snapshot(int(np.clip(np.floor(t - est.t0), 0, est.n_steps - 1)))

    def status(self) -> str:
        if self.estimate is None:
            return f"**Wind filter not run:** {self.error}"
        w = self.estimate
        return (f"{len(w.observations):,} reports of {len(set(w.observations.icao24))} aircraft "
                f"over {w.n_steps:,} s; own track: {w.own.label}; rerun in "
                f"{1000 * self.seconds:.0f} ms; *Reset* gives the defaults for "
                f"{self.app.wind_kind.label}")
