"""Runs that tabs share: a class opening the same file with the same settings computes each
wind estimate and each particle-filter run once.

:class:`RunCache` belongs to the server's :class:`viz_app.shared.app_data.AppData`. Wind estimates
are keyed by their :class:`core.wind.WindSettings` (frozen, hashable) and computed under a per-key
lock (:class:`viz_app.shared.once_per_key.LruOnce`), so 30 tabs connecting at once run the filter
once; so is each run's segment posterior, on demand. A particle-filter run is keyed by (target,
type, :class:`core.mass.MassSettings`, wind settings) and shared while it is still running: the
first tab's thread computes it into a :class:`SharedMassRun`, the others follow its snapshots as
they come. All are bounded: wind and posteriors by count (``WIND_ENTRIES``, ``POSTERIOR_ENTRIES``),
mass by the bytes of the snapshots' particle arrays (``MASS_BYTES``); the least recently used goes
first (a tab that holds it keeps its own reference; nothing a tab shows disappears)."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from core.mass import ClimbPosterior, FilterParams, MassRun, MassSnapshot, SegmentPosterior
from core.wind import WindEstimate, WindSettings
from viz_app.shared.once_per_key import LruOnce

WIND_ENTRIES = 16
POSTERIOR_ENTRIES = 16
MASS_BYTES = 768 * 2**20


def snapshot_bytes(s: MassSnapshot) -> int:
    """Bytes of a snapshot's arrays (the shown particles dominate)."""
    p = s.particles
    arrays = [getattr(p, f) for f in getattr(p, "__dataclass_fields__", {})]
    arrays += [s.display_index, s.log_weights, s.ancestors]
    return int(sum(np.asarray(a).nbytes for a in arrays if isinstance(a, np.ndarray)))


@dataclass
class SharedMassRun:
    """One particle-filter run that several tabs read; filled by the thread that computes it."""

    snapshots: list[MassSnapshot] = field(default_factory=list)
    total: int = 0
    params: FilterParams | None = None
    truth: dict[str, float | None] | None = None
    segment: tuple[float, float] | None = None
    run: MassRun | None = None  # the run played (under "evidence": the chosen model's)
    evidence: dict[str, dict[str, float | None]] | None = None  # log evidence of n1–n4
    error: str = ""
    finished: bool = False
    nbytes: int = 0
    followers: int = 0  # tabs reading it; the computing thread stops when none is left
    changed: threading.Condition = field(default_factory=threading.Condition)

    def publish(self, **kw: Any) -> None:
        with self.changed:
            for k, v in kw.items():
                setattr(self, k, v)
            self.changed.notify_all()

    def append(self, snap: MassSnapshot) -> None:
        with self.changed:
            self.snapshots.append(snap)
            self.nbytes += snapshot_bytes(snap)
            self.changed.notify_all()

    def wait(self, seen: int, timeout: float) -> None:
        """Until there are more than ``seen`` snapshots, the run finished, or ``timeout``."""
        with self.changed:
            if len(self.snapshots) <= seen and not self.finished:
                self.changed.wait(timeout)


class RunCache:
    """The server's shared runs (thread-safe)."""

    def __init__(self, wind_entries: int = WIND_ENTRIES, mass_bytes: int = MASS_BYTES) -> None:
        self.wind_entries, self.mass_bytes = wind_entries, mass_bytes
        self._lock = threading.Lock()
        self._wind: LruOnce[WindEstimate] = LruOnce(self._lock, wind_entries)
        self._posterior: LruOnce[SegmentPosterior] = LruOnce(self._lock, POSTERIOR_ENTRIES)
        self._climb: LruOnce[ClimbPosterior] = LruOnce(self._lock, POSTERIOR_ENTRIES)
        self._mass: OrderedDict[Hashable, SharedMassRun] = OrderedDict()
        self.mass_runs = 0  # particle-filter runs started

    def wind(self, settings: WindSettings, compute: Callable[[], WindEstimate]
             ) -> WindEstimate:
        """The estimate of ``settings``, computed once however many tabs ask at once (an error
        in ``compute`` propagates and nothing is kept)."""
        return self._wind.get(settings, compute)

    def posterior(self, key: Hashable, compute: Callable[[], SegmentPosterior]
                  ) -> SegmentPosterior:
        """The segment posterior of the run ``key`` (``core.mass.segment_posterior``), computed
        once however many tabs ask."""
        return self._posterior.get(key, compute)

    def climb(self, key: Hashable, compute: Callable[[], ClimbPosterior]) -> ClimbPosterior:
        """The whole climb's posterior of ``key`` (``core.mass.climb_posterior``), computed
        once however many tabs ask."""
        return self._climb.get(key, compute)

    @property
    def climb_runs(self) -> int:
        return self._climb.computed

    @property
    def wind_runs(self) -> int:
        """Wind estimates computed (tests, benchmarks)."""
        return self._wind.computed

    @property
    def posterior_runs(self) -> int:
        return self._posterior.computed

    def mass(self, key: Hashable) -> tuple[SharedMassRun, bool]:
        """The shared run of ``key`` and whether the caller must compute it (a new one)."""
        with self._lock:
            run = self._mass.get(key)
            if run is not None:
                with run.changed:
                    if not run.error:
                        run.followers += 1
                        self._mass.move_to_end(key)
                        return run, False
            run = SharedMassRun(followers=1)
            self._mass[key] = run
            self.mass_runs += 1
            self._evict()
            return run, True

    @staticmethod
    def leave(run: SharedMassRun) -> None:
        """A tab stopped reading ``run``."""
        with run.changed:
            run.followers -= 1

    def forget(self, key: Hashable, run: SharedMassRun) -> None:
        """Drop a run that failed or was cut short, so the next ask computes it again."""
        with self._lock:
            if self._mass.get(key) is run:
                del self._mass[key]

    def _evict(self) -> None:
        total = sum(r.nbytes for r in self._mass.values())
        while total > self.mass_bytes and len(self._mass) > 1:
            _, old = self._mass.popitem(last=False)
            total -= old.nbytes

    @property
    def mass_nbytes(self) -> int:
        with self._lock:
            return sum(r.nbytes for r in self._mass.values())
