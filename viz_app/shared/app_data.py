"""What every browser tab reads: the flight and what is derived from it once per server.

:class:`AppData` is built before the server starts (a bad file ends there, with the core's
one-line error) and only read afterwards, by every tab's :class:`viz_app.session.session.Session`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core import Flight
from core.mass import no_climb, pick_target
from core.wind import (
    KindDefaults,
    OwnTrack,
    WindObservations,
    WindSettings,
    WindTruthTable,
    default_settings,
    defaults_for,
    truth_beside,
    wind_observations,
)
from viz_app.scene.runway import Runway, estimate_runways
from viz_app.scene.traffic import Traffic
from viz_app.shared.run_cache import RunCache

# The particles a new tab's mass filter starts with: on every bundled file with a truth its
# ±2σ covers the truth in most seeds and the cloud does not collapse at this count (at 10,000 the
# sample's seed 0 was +9.8 % with η 1.07: tests/viz_app/tabs/mass/test_tab_default.py); the compiled
# step does 100k particles in ~14 ms, so a 30-s take-off reruns in under half a second.
TAB_PARTICLES = 100_000

@dataclass
class AppData:
    """The flight, the own track, the mass target and what the tabs draw from them."""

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
    particles: int = TAB_PARTICLES  # the mass filter's particle count a new tab starts with
    cache: RunCache = field(default_factory=RunCache)  # runs the tabs share

    @classmethod
    def load(cls, flight: Flight, own: OwnTrack, target: str | None = None,
             aircraft: str | None = None, particles: int = TAB_PARTICLES) -> AppData:
        t = flight.frame["timestamp"].to_numpy(dtype=float)
        obs = wind_observations(flight)
        note = ""
        if target is None:
            try:
                target = pick_target(flight)
            except Exception as exc:
                note = f"no target: {exc}"
            if target is None and not note:
                note = no_climb(flight)
        return cls(flight=flight, own=own, target=target.lower() if target else None,
                   aircraft=aircraft, observations=obs,
                   d_nm=own.distance_nm(obs.east_m, obs.north_m),
                   traffic=Traffic(flight), runways=estimate_runways(flight),
                   t_start=float(np.floor(t.min())),
                   duration_s=int(np.ceil(t.max()) - np.floor(t.min())),
                   mass_note=note, particles=particles, wind_truth=truth_beside(flight.path))

    @property
    def wind_defaults(self) -> WindSettings:
        """The wind settings a tab starts with: R_alt, α, Q of the file's kind of report."""
        return default_settings(self.observations)

    @property
    def wind_kind(self) -> KindDefaults:
        return defaults_for(self.observations)

    @property
    def mass_available(self) -> bool:
        """Whether the mass filter has a target to run on."""
        return self.target is not None

    def clip_time(self, time_s: float) -> int:
        """Seconds since the first report, as a whole second within the file's span."""
        if not np.isfinite(time_s):
            return 0
        return int(np.clip(int(time_s), 0, self.duration_s))
