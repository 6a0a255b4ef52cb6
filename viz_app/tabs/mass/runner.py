"""The particle filter of one tab, run in a background thread that the page never waits on.

:meth:`MassRunner.start` runs the filter from the start (same seed, so the same settings give
the same run) in a new thread; a run that was going on is abandoned: each run carries a
generation number and stops at its next step once :attr:`MassRunner.generation` has moved on.
The runner owns what the run produced (snapshots, truth, segment, filter parameters, error)
and tells its listener, under the tab's lock, every ``UI_EVERY_S`` and when the run ends.
The filter uses the wind profile given at the start for a target without an air vector
(``core.mass.segment``).
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Callable, Hashable, Iterable
from typing import TypeVar

import numpy as np

from core.mass import (
    CLIMB,
    EVIDENCE,
    FILTER,
    NOISE_MODELS,
    POSTERIOR,
    ClimbPosterior,
    FilterParams,
    MassRun,
    MassSettings,
    MassSnapshot,
    SegmentPosterior,
    answerer,
    choose_by_evidence,
    climb_may_answer,
    climb_posterior,
    climb_segment,
    prepare_mass_run,
    run_mass_filter,
    segment_posterior,
)
from core.wind import WindEstimate
from viz_app.shared.app_data import AppData
from viz_app.shared.run_cache import SharedMassRun

log = logging.getLogger("viz_app")
T = TypeVar("T")

UI_EVERY_S = 0.25  # the listener hears of a running filter at most this often


class _Abandoned(Exception):
    """No tab reads the shared run any more: the running choice of the noise model stops."""


class MassRunner:
    """Background runs of the particle filter on the app's target; one at a time counts."""

    def __init__(self, app: AppData, lock: threading.RLock,
                 listener: Callable[[], None], name: str = "mass") -> None:
        self.app, self.lock, self.listener, self.name = app, lock, listener, name
        self.target: str | None = app.target  # this tab's choice (the app's by default)
        self.aircraft: str | None = app.aircraft  # type override; None: the file's typecode
        self.generation = 0  # bumped by every start and by close: older runs stop
        self.snapshots: list[MassSnapshot] = []
        self.total = 0  # steps of the current run (0: not known yet)
        self.settings: MassSettings | None = None  # of the current run
        self.params: FilterParams | None = None
        self.truth: dict[str, float | None] | None = None  # {"mass_kg", "eta"} of a simulated file
        self.segment: tuple[float, float] | None = None  # the target's climb (unix s)
        self.error = ""
        self.run: MassRun | None = None  # what the current run runs (the chosen model's)
        self.evidence: dict[str, dict[str, float | None]] | None = None  # noise "evidence"
        self.posterior: SegmentPosterior | None = None  # of the finished run, on demand
        self.posterior_note = ""  # "computing…", or why there is none
        self.climb: ClimbPosterior | None = None  # the whole climb's, on demand
        self.climb_note = ""
        self._wind: WindEstimate | None = None  # of the current run
        self._key: Hashable | None = None  # the current run's key in the run cache
        self.thread: threading.Thread | None = None
        self.closed = False

    # --- runs ---------------------------------------------------------------------------------

    def start(self, settings: MassSettings, wind: WindEstimate | None) -> None:
        """Run the filter with ``settings`` from the start, abandoning the run going on."""
        with self.lock:
            if self.closed or self.target is None or self.aircraft is None:
                return
            self.generation += 1
            gen = self.generation
            self.settings = settings
            self.snapshots, self.total, self.error = [], 0, ""
            self.run, self.evidence = None, None
            self.posterior, self.posterior_note = None, ""
            self.climb, self.climb_note, self._wind = None, "", wind
            self._key = (self.target, self.aircraft, settings, wind.settings if wind else None)
        th = threading.Thread(target=self._work, args=(gen, settings, wind), daemon=True,
                              name=f"{self.name}-{gen}")
        self.thread = th
        th.start()

    def choose(self, target: str | None, aircraft: str | None) -> None:
        """Another target or type: what the last run produced no longer applies."""
        with self.lock:
            self.generation += 1
            self.target, self.aircraft = target, aircraft
            self.snapshots, self.total, self.error = [], 0, ""
            self.segment = self.truth = self.params = None
            self.run = self.evidence = self.posterior = self.climb = None
            self.posterior_note = self.climb_note = ""

    def close(self) -> None:
        with self.lock:
            self.closed = True
            self.generation += 1

    @property
    def running(self) -> bool:
        th = self.thread
        return th is not None and th.is_alive()

    @property
    def done(self) -> bool:
        """The current run went through every step."""
        return bool(self.snapshots) and len(self.snapshots) == self.total

    def _current(self, gen: int) -> bool:
        return gen == self.generation

    def _work(self, gen: int, settings: MassSettings, wind: WindEstimate | None) -> None:
        """Follow the shared run of these settings (computing it when no tab has yet)."""
        cache = self.app.cache
        key = (self.target, self.aircraft, settings, wind.settings if wind else None)
        shared, compute = cache.mass(key)
        try:
            if compute:
                threading.Thread(target=self._compute, args=(shared, key, settings, wind),
                                 daemon=True, name=f"{self.name}-compute-{gen}").start()
            self._follow(gen, shared)
        finally:
            cache.leave(shared)

    def _follow(self, gen: int, shared: SharedMassRun) -> None:
        seen, last_ui = 0, 0.0
        while True:
            shared.wait(seen, UI_EVERY_S)
            with shared.changed:
                new = shared.snapshots[seen:]
                finished, error = shared.finished, shared.error
                meta = (shared.truth, shared.segment, shared.params, shared.total)
                run, evidence = shared.run, shared.evidence
            with self.lock:
                if not self._current(gen):
                    return
                if error:
                    self.error = error
                    self.listener()
                    return
                if meta[2] is not None:
                    self.truth, self.segment, self.params, self.total = meta
                    self.run, self.evidence = run, evidence
                self.snapshots.extend(new)
                seen += len(new)
                now = time.perf_counter()
                if finished or (new and now - last_ui > UI_EVERY_S):
                    last_ui = now
                    self.listener()
                if finished:
                    return

    def _compute(self, shared: SharedMassRun, key: Hashable, settings: MassSettings,
                 wind: WindEstimate | None) -> None:
        """Run the filter into ``shared`` until done or no tab reads it any more."""
        try:
            run = prepare_mass_run(self.app.flight, settings, target=key[0],  # type: ignore[index]
                                   aircraft=key[1], wind_profile=wind)  # type: ignore[index]
            evidence = None
            snapshots: Iterable[MassSnapshot] | None = None
            if run.settings.noise_model == EVIDENCE:  # n1–n4, then the best one's snapshots
                def still(_k: int, _n: int) -> None:
                    if shared.followers <= 0:
                        raise _Abandoned

                kept: list[MassSnapshot] = []
                est = choose_by_evidence(run, still, kept)
                evidence, best, snapshots = est.evidence, est.noise_model, kept
                run = dataclasses.replace(
                    run, params=dataclasses.replace(run.params, noise=NOISE_MODELS[best]),
                    settings=dataclasses.replace(run.settings, noise_model=best))
            seg = run.segment
            truth = None
            if seg.truth_mass_kg is not None or seg.truth_eta is not None:
                truth = {"mass_kg": seg.truth_mass_kg, "eta": seg.truth_eta}
            shared.publish(truth=truth, segment=(seg.t0, seg.t1), params=run.params,
                           total=len(seg.observations), run=run, evidence=evidence)
            if snapshots is None:
                snapshots = run_mass_filter(seg.observations, run.params, settings.seed)
            for snap in snapshots:
                with shared.changed:
                    if shared.followers <= 0:
                        shared.error = "abandoned"  # nobody reads it: stop, compute anew later
                        shared.finished = True
                        break
                shared.append(snap)
            else:
                shared.publish(finished=True)
                return
        except _Abandoned:
            shared.publish(error="abandoned", finished=True)
        except Exception as exc:
            log.warning("mass filter failed: %s", exc)
            shared.publish(error=str(exc), finished=True)
        self.app.cache.forget(key, shared)

    def want_posterior(self) -> None:
        """Compute the finished run's segment posterior in the background (once per run for
        every tab, through the run cache); the listener hears when it is there."""
        with self.lock:
            if not self.done or self.run is None or self.posterior is not None \
                    or self.posterior_note:
                return
            gen, run, key = self.generation, self.run, self._key
            self.posterior_note = "computing the segment posterior…"

        def store(post: SegmentPosterior | None, note: str) -> None:
            self.posterior, self.posterior_note = post, note

        self._in_background(gen, "segment posterior", lambda: self.app.cache.posterior(
            key, lambda: segment_posterior(run.segment.observations, run.params)), store)

    def want_climb(self) -> None:
        """Compute the whole climb's posterior for the finished run's target, type, noise model,
        σ_T and wind in the background (once for every tab); the listener hears when done."""
        with self.lock:
            if not self.done or self.run is None or self.climb is not None or self.climb_note:
                return
            gen, s, wind = self.generation, self.run.settings, self._wind
            key = (self.target, self.aircraft, s.noise_model, s.thrust_error,
                   wind.settings if wind else None)
            self.climb_note = "computing the whole climb's ridges…"

        def store(post: ClimbPosterior | None, note: str) -> None:
            self.climb, self.climb_note = post, note

        self._in_background(gen, "whole-climb ridges", lambda: self.app.cache.climb(
            key, lambda: climb_posterior(self.app.flight, s, target=key[0], aircraft=key[1],
                                         wind_profile=wind)), store)

    def _in_background(self, gen: int, what: str, compute: Callable[[], T],
                       store: Callable[[T | None, str], None]) -> None:
        """``compute()`` on a thread of its own; its result, or None and "no <what>: why",
        goes to ``store`` under the lock (the listener told) while run ``gen`` is current."""
        def work() -> None:
            result, note = None, ""
            try:
                result = compute()
            except Exception as exc:
                log.warning("%s failed: %s", what, exc)
                note = f"no {what}: {exc}"
            with self.lock:
                if self._current(gen):
                    store(result, note)
                    self.listener()

        threading.Thread(target=work, daemon=True,
                         name=f"{self.name}-{what.replace(' ', '-')}-{gen}").start()

    # --- reading ------------------------------------------------------------------------------

    def target_segment(self) -> tuple[float, float] | None:
        """The target's climb (unix s): the run's, or found on its own before a run has one."""
        with self.lock:
            if self.segment is not None or self.target is None:
                return self.segment
            target = self.target
        try:
            seg = climb_segment(self.app.flight, target)
        except Exception:  # no usable climb: nothing to go to
            return None
        with self.lock:
            self.segment = self.segment or (seg.t0, seg.t1)
            return self.segment

    def _posterior_answers(self) -> bool:
        """The finished run is one the segment posterior answers (``core.mass.answer``: a
        segment other than the take-off's)."""
        run = self.run
        return self.done and run is not None \
            and answerer(run.settings.answer, run.segment_choice) == POSTERIOR

    def climb_may_answer(self) -> bool:
        """The finished run is one where the whole climb's posterior answers if its pieces
        agree (``core.mass.answer``): ``auto``, a segment other than the take-off's."""
        run = self.run
        return self._posterior_answers() and run is not None and climb_may_answer(
            run.settings.answer, run.settings.segment_choice, run.segment_choice)

    def answered_by(self) -> str:
        """Which estimate answers for the finished run (``core.mass.answer``); the segment
        posterior while the whole climb's is being computed."""
        climb = self.climb
        if self.climb_may_answer() and climb is not None and climb.answers:
            return CLIMB
        return POSTERIOR if self._posterior_answers() and self.posterior is not None else FILTER

    def answer(self) -> SegmentPosterior | None:
        """The posterior that answers for the finished run (the whole climb's over its mass at
        ``climb.t_ref``, or the segment's), else None: the particle filter answers."""
        by = self.answered_by()
        if by == CLIMB and self.climb is not None:
            return self.climb.posterior
        return self.posterior if by == POSTERIOR else None

    def answer_failed(self) -> str:
        """Why the segment posterior, which should answer, could not ("" when it did or
        should not)."""
        failed = self.posterior is None and self.posterior_note.startswith("no ")
        return self.posterior_note if failed and self._posterior_answers() else ""

    def step_at(self, t: float, follow: bool) -> int:
        """Index of the snapshot to show at ``t`` (unix s; ``follow`` False: the latest one);
        -1 when there is none yet."""
        snaps = self.snapshots
        if not snaps:
            return -1
        if not follow:
            return len(snaps) - 1
        times = np.array([s.t for s in snaps])
        return int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(snaps) - 1))
