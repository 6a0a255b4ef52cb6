"""Noise-model debugging in one tab's session: consistency panels, Tune from data, the evidence
of n1–n4 and the A/B compare, joined to the session through a few calls.

The session builds the widgets inside its tabs (:meth:`NoiseDebugging.build_wind`,
:meth:`build_mass`, :meth:`build_compare`) and tells this object what changed
(:meth:`wind_changed`, :meth:`time_changed`, :meth:`mass_shown`, :meth:`mass_started`,
:meth:`mass_finished`). Long work runs in daemon threads of its own, each abandoned when a newer
request or the tab's closing supersedes it; what it finds goes back to the session through the
callbacks given at construction (``apply_wind`` moves the wind sliders).

- Tune from data: ``core.wind.checked_tuning`` (for Mode-S-derived winds the
  leave-aircraft-out score minimised, for reported winds the innovation log-likelihood with a
  per-aircraft bias; applied only when it predicts the aircraft left out of the profile better
  than the current settings), then ``likelihood_surface``: for a leave-aircraft-out fit over
  R_alt × Q spanning the fit and the settings before it, else on a :data:`SURFACE_POINTS`²
  grid around the result (R_alt × α, or R_alt × Q when α is not fitted); progress shows in the
  Wind tab, the page stays live.
- Evidence of n1–n4: after each particle-filter run the three other models are run on the same
  seed and segment (the run's own numbers are read from its snapshots, not run again); with the
  noise model "evidence" the four run first and the best one's snapshots are played.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from core import Flight
from core.mass import (
    EVIDENCE,
    NOISE_MODELS,
    MassEstimate,
    MassRun,
    MassSettings,
    choose_by_evidence,
    coverage,
    prepare_mass_run,
    run_prepared,
)
from core.wind import (
    BOUNDS,
    OwnTrack,
    TuneData,
    TuneResult,
    WindEstimate,
    WindObservations,
    WindSettings,
    checked_tuning,
    likelihood_surface,
)
from viz_app.shared.consistency_figures import surface_figure
from viz_app.tabs.compare.panel import ComparePanel
from viz_app.tabs.learn.lessons.consistency import consistency_lesson, consistency_questions
from viz_app.tabs.mass.consistency_panel import MassConsistencyPanel
from viz_app.tabs.wind.consistency_panel import WindConsistencyPanel

log = logging.getLogger("viz_app")

SURFACE_POINTS = 5  # per axis of the likelihood surface
SURFACE_SPAN = 10.0  # the surface covers value / span .. value · span on each axis
TUNE_SHARE = 0.7  # of the progress bar for the fit; the surface takes the rest


class Superseded(Exception):
    """A background run that a newer request (or the tab's closing) has made useless."""


def settings_dict(settings: Any) -> dict:
    """Mass settings as the keyword arguments of ``prepare_mass_run`` (a dict or a dataclass)."""
    if dataclasses.is_dataclass(settings) and not isinstance(settings, type):
        return dataclasses.asdict(settings)
    return dict(settings)


def summary_of_snapshots(snapshots: list) -> dict[str, float | None]:
    """The numbers of ``MassEstimate.evidence_summary`` read from a finished run's snapshots."""
    last = snapshots[-1]
    steps = [s.consistency for s in snapshots]
    return {"log_evidence": float(sum(c.log_evidence for c in steps)),
            "predictive_inside_95": coverage(steps), "mass_kg": last.mass_mean_kg,
            "mass_std_kg": last.mass_std_kg, "eta": last.eta_mean, "eta_std": last.eta_std}


def _spanning(a: float, b: float, points: int = SURFACE_POINTS + 2) -> np.ndarray:
    """Log-spaced values over a and b with a factor √SURFACE_SPAN beyond each (a Q of 0 counts
    as the fit's lower bound of Q)."""
    a, b = max(a, BOUNDS["q"][0]), max(b, BOUNDS["q"][0])
    lo, hi = min(a, b) / SURFACE_SPAN**0.5, max(a, b) * SURFACE_SPAN**0.5
    return np.logspace(np.log10(lo), np.log10(hi), points)


class NoiseDebugging:
    """The noise-model tools of one session (module docstring)."""

    def __init__(self, *, flight: Flight, target: str | None, aircraft: str | None,
                 own: OwnTrack, observations: WindObservations, d_nm: np.ndarray,
                 apply_wind: Callable[[WindSettings], None],
                 current: Callable[[], tuple[WindEstimate | None, WindSettings,
                                             MassSettings | None]],
                 notify: Callable[[str, str, bool], None],
                 closed: threading.Event,
                 choice: Callable[[], tuple[str | None, str | None, bool]] | None = None
                 ) -> None:
        self.flight, self.target, self.aircraft = flight, target, aircraft
        # the Mass tab's target, type and whether the filter can run on them (None: the ones
        # given here, for good)
        self.choice = choice or (lambda: (target, aircraft, target is not None))
        self.own, self.observations, self.d_nm = own, observations, d_nm
        self.apply_wind, self.current, self.notify = apply_wind, current, notify
        self.closed = closed
        self.lock = threading.RLock()
        self.wind_panel: WindConsistencyPanel | None = None
        self.mass_panel: MassConsistencyPanel | None = None
        self.compare: ComparePanel | None = None
        self.tune_generation = 0
        self.tune_thread: threading.Thread | None = None
        self.tune_result: TuneResult | None = None
        self.evidence: dict | None = None
        self.evidence_model: str | None = None
        self.evidence_generation = 0
        self.evidence_thread: threading.Thread | None = None
        self._run_seen = 0  # the mass runner's generation last heard of
        self._evidence_started = 0  # the generation whose other models were started

    # --- widgets ----------------------------------------------------------------------------

    def build_wind(self, gui: viser.GuiApi) -> None:
        self.wind_panel = WindConsistencyPanel(gui)
        self.wind_panel.tune.on_click(lambda _: self.start_tuning())

    def build_mass(self, gui: viser.GuiApi) -> None:
        self.mass_panel = MassConsistencyPanel(gui)

    def build_compare(self, gui: viser.GuiApi) -> None:
        self.compare = ComparePanel(gui, self.run_mass if self.target else None)
        self.compare.pin.on_click(lambda _: self._guard(self.pin))
        self.compare.clear.on_click(lambda _: self._guard(self.compare.clear_a))

    def _guard(self, fn: Callable[[], None]) -> None:
        try:
            fn()
        except Exception as exc:
            log.warning("noise tools: %s", exc)
            self.notify("Not applied", str(exc), True)

    # --- what the session tells -------------------------------------------------------------

    def wind_changed(self, wind: WindEstimate | None, settings: WindSettings, t_now: float
                     ) -> None:
        if self.wind_panel is not None:
            self.wind_panel.set_estimate(wind, t_now)
        if self.compare is not None and self.compare.a is not None:
            _, _, mass = self.current()
            self.compare.set_b(wind, settings, self._mass_dict(mass))

    def time_changed(self, wind: WindEstimate | None, t_now: float) -> None:
        if self.wind_panel is not None and wind is not None:
            self.wind_panel.show_time(wind, t_now)
        if self.compare is not None:
            self.compare.show_time(t_now)

    def mass_shown(self, snapshots: list, upto: int) -> None:
        if self.mass_panel is not None:
            self.mass_panel.show(snapshots, upto)

    def mass_started(self, mass_settings: MassSettings) -> None:
        """A new particle-filter run: the old evidence is void, B follows the controls."""
        with self.lock:
            self.evidence_generation += 1
            self.evidence, self.evidence_model = None, None
        if self.mass_panel is not None:
            self.mass_panel.show_models(None)
        if self.compare is not None and self.compare.a is not None:
            wind, wind_settings, _ = self.current()
            self.compare.set_b(wind, wind_settings, self._mass_dict(mass_settings))

    def mass_progress(self, runner: Any, step: int) -> None:
        """The session's mass runner has news (under the tab's lock): a new run voids the
        evidence and moves B; a finished run starts the evidence of the other models."""
        gen = runner.generation
        if gen != self._run_seen:
            self._run_seen = gen
            if runner.settings is not None:
                self.mass_started(runner.settings)
        self.mass_shown(runner.snapshots, step)
        if runner.done and gen != self._evidence_started and runner.run is not None:
            self._evidence_started = gen
            if runner.evidence is not None:  # noise model "evidence": the four ran first
                chosen = runner.run.settings.noise_model
                with self.lock:
                    if self.mass_panel is not None:
                        self.mass_panel.show_models(runner.evidence, chosen)
                    self.evidence, self.evidence_model = runner.evidence, chosen
                return
            th = threading.Thread(
                target=self.mass_finished,
                args=(runner.run, list(runner.snapshots), lambda: runner.generation == gen),
                daemon=True, name=f"evidence-{gen}")
            self.evidence_thread = th
            th.start()

    def mass_finished(self, run: MassRun, snapshots: list,
                      still_current: Callable[[], bool]) -> None:
        """After a run (in a thread of its own): the evidence of the other three models."""
        if self.mass_panel is None or not snapshots:
            return
        with self.lock:
            gen = self.evidence_generation
        own = run.params.noise.name
        others = [n for n in NOISE_MODELS if n != own]
        found: dict[str, dict] = {own: summary_of_snapshots(snapshots)}

        def current() -> bool:
            return still_current() and gen == self.evidence_generation and \
                not self.closed.is_set()

        panel = self.mass_panel
        try:
            for i, name in enumerate(others):
                def step(k: int, total: int, i: int = i) -> None:
                    with self.lock:  # close() takes it: the tab's handles outlive this write
                        if not current():
                            raise Superseded
                        panel.models_running(i * total + k, len(others) * total)

                one = dataclasses.replace(
                    run, params=dataclasses.replace(run.params, noise=NOISE_MODELS[name]),
                    settings=dataclasses.replace(run.settings, noise_model=name))
                found[name] = run_prepared(one, step).evidence_summary()
        except Superseded:
            return
        evidence = {n: found[n] for n in NOISE_MODELS}
        with self.lock:
            if not current():
                return
            panel.show_models(evidence, own)
            self.evidence, self.evidence_model = evidence, own

    # --- Tune from data ---------------------------------------------------------------------

    def start_tuning(self) -> None:
        """Fit the wind settings in the background (module docstring)."""
        with self.lock:
            self.tune_generation += 1
            gen = self.tune_generation
        _, settings, _ = self.current()
        if self.wind_panel is not None:
            self.wind_panel.tuning(0.0, "*Tuning from data: fitting R_alt, α and Q…*")
        th = threading.Thread(target=self._tune_worker, args=(gen, settings), daemon=True,
                              name=f"tune-{gen}")
        self.tune_thread = th
        th.start()

    def _tune_worker(self, gen: int, start: WindSettings) -> None:
        panel = self.wind_panel

        def live() -> bool:
            return gen == self.tune_generation and not self.closed.is_set()

        def fit_progress(k: int, total: int) -> None:
            if not live():
                raise Superseded
            if panel is not None:
                panel.tuning(TUNE_SHARE * k / max(total, 1),
                             f"*Tuning from data: run {k} (at most {total})…*")

        def surface_progress(k: int, total: int) -> None:
            if not live():
                raise Superseded
            if panel is not None:
                panel.tuning(TUNE_SHARE + (1 - TUNE_SHARE) * k / max(total, 1),
                             f"*Likelihood surface: {k} of {total} runs…*")

        try:
            result = checked_tuning(self.flight, start, self.own, self.observations,
                                    fit_progress)
            self.tune_result = result
            if not result.ok:
                if panel is not None and live():
                    check = f" {result.check.line()}." if result.check is not None else ""
                    unapplied = result.unapplied_values()
                    fit = f" The fit, not applied: {unapplied}." if unapplied else ""
                    panel.tuning(None, f"**Not tuned:** {result.message}.{fit}{check}")
                return
            data = TuneData.from_flight(self.flight, result.settings, self.own,
                                        self.observations, self.d_nm)
            if live():
                self.apply_wind(result.settings)
            if result.objective == "held-out":  # R_alt × Q, over both the fit and the start
                y_name = "q"
                xs, ys = (_spanning(getattr(start, n), getattr(result.settings, n))
                          for n in ("r_alt", "q"))
                surf = likelihood_surface(data, result.settings, "r_alt", xs, "q", ys,
                                          progress=surface_progress)
            else:
                y_name = "alpha" if "alpha" in result.fitted else "q"
                surf = likelihood_surface(data, result.settings, "r_alt", y_name=y_name,
                                          points=SURFACE_POINTS, span=SURFACE_SPAN,
                                          progress=surface_progress)
        except Superseded:
            return
        except Exception as exc:  # one line in the tab, the server goes on
            log.warning("tuning failed: %s", exc)
            if panel is not None and live():
                panel.tuning(None, f"**Not tuned:** {exc}")
            return
        if panel is None or not live():
            return
        labels = {"r_alt": "R_alt (m/s)²", "alpha": "α (m/s)²/NM", "q": "Q (m/s)²/s"}
        chosen = result.settings
        panel.show_surface(surface_figure(
            surf.x, surf.y, surf.log_lik, x_label=labels["r_alt"], y_label=labels[y_name],
            best=(chosen.r_alt, getattr(chosen, y_name)),
            current=(start.r_alt, getattr(start, y_name)),
            best_label="fit" if result.objective == "held-out" else "best"))
        values = ", ".join(f"{n} {getattr(chosen, n):.4g}" for n in result.fitted)
        check = f" {result.check.line()}." if result.check is not None else ""
        panel.tuning(None, f"**Tuned:** {values} (objective: {result.objective}); "
                           f"{result.what()}.{check} The sliders moved there.")

    # --- A/B compare ------------------------------------------------------------------------

    def _mass_dict(self, mass: Any) -> dict | None:
        """A side's mass settings with the Mass tab's target and type (None: it cannot run)."""
        target, aircraft, runs = self.choice()
        if mass is None or not runs:
            return None
        return {**settings_dict(mass), "target": target, "aircraft": aircraft}

    def run_mass(self, settings: dict, wind: WindEstimate | None,
                 progress: Callable[[int, int], None]) -> MassEstimate:
        """One compare run of the particle filter on the side's target and type (the Mass
        tab's when it was pinned or changed)."""
        settings = dict(settings)
        target = settings.pop("target", self.target)
        aircraft = settings.pop("aircraft", self.aircraft)
        run = prepare_mass_run(self.flight, target=target, aircraft=aircraft,
                               wind_profile=wind, **settings)
        if run.settings.noise_model == EVIDENCE:
            return choose_by_evidence(run, progress)
        return run_prepared(run, progress)

    def pin(self) -> None:
        if self.compare is None:
            return
        wind, wind_settings, mass = self.current()
        self.compare.pin_a(wind, wind_settings, self._mass_dict(mass))

    def close(self) -> None:
        """The tab closes: every background run stops at its next step."""
        self.closed.set()
        with self.lock:
            self.tune_generation += 1
            self.evidence_generation += 1
        if self.compare is not None:
            self.compare.stop()

    # --- Learn tab --------------------------------------------------------------------------

    def lesson(self, wind: WindEstimate | None, t_now: float, snapshots: list, upto: int,
               model: str | None) -> str:
        return consistency_lesson(wind, t_now, snapshots, upto, self.evidence, model)

    @staticmethod
    def questions() -> list:
        return consistency_questions()


__all__ = ["NoiseDebugging", "settings_dict", "summary_of_snapshots"]
