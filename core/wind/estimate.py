"""Run the wind-profile filters over a flight file: what ``viz-app estimate`` and the app call.

As in the paper, speed and direction are filtered separately ("to avoid non-linearities", I.B).
The direction filter is given the speed filter's R_alt, α, Q and P0 times ``DIRECTION_SCALE``
(deg per m/s)²: at a typical 10 m/s wind, 1 m/s across the wind is 5.7° of direction, so one set
of sliders moves both filters alike. The ``components`` variant (not in the paper) filters the
east and north wind components with the speed filter's parameters instead.

Initial state, eq. (1): speed on the power law through the first observation (or through a given
nominal wind V0 at h0); direction constant at the first observation's (the paper gives no
direction profile); components: the power law scales both components of the first observation.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from core.flight import Flight
from core.limits import check_fields
from core.timegrid import EMPTY_GAP_S
from core.vectors import speed_direction_from_uv, uv_from_speed_direction
from core.wind.bins import AltitudeBins
from core.wind.consistency import Consistency
from core.wind.defaults import DEFAULTS, with_kind_defaults
from core.wind.kalman import JointRun, WindFilterParams, WindFilterRun, power_law
from core.wind.observations import WindObservations, wind_observations
from core.wind.own_track import OwnTrack, ground_station

DIRECTION_SCALE = DEFAULTS["derived"].direction_scale  # (deg per m/s)², see module docstring
VARIANTS = ("speed_direction", "components")


@dataclass(frozen=True)
class WindSettings:
    """What a learner can change. Variances of the speed filter, in (m/s)²."""

    bin_ft: float = 500.0
    top_ft: float = 10000.0
    # R_alt, α, Q: Mode-S-derived winds' defaults (core.wind.defaults has each kind's)
    r_alt: float = DEFAULTS["derived"].r_alt  # (m/s)², eq. (10)
    alpha: float = DEFAULTS["derived"].alpha  # (m/s)² per NM, eq. (10), the paper's value
    q: float = DEFAULTS["derived"].q  # (m/s)² per second, eq. (12)
    p0: float = 100.0  # (m/s)², "large initial P"
    variant: str = "speed_direction"
    max_distance_nm: float = 20.0  # reports farther from the own track are outside the area
    nominal: tuple[float, float, float] | None = None  # V0 (m/s), h0 (ft), direction FROM (deg)
    direction_scale: float = DIRECTION_SCALE  # (deg per m/s)², direction variances / speed's
    bias_var: float = 0.0  # (m/s)², per-aircraft bias (core.wind.aircraft_bias); 0: off
    bias_tau_s: float = 600.0  # s, its correlation time

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {self.variant}")
        if not self.direction_scale > 0:
            raise ValueError(f"direction_scale must be > 0, got {self.direction_scale}")
        check_fields(self, {"alpha": "alpha", "q": "q", "r_alt": "r_alt", "bin_ft": "bin_ft",
                            "top_ft": "top_ft", "max_distance_nm": "max_distance_nm"})
        AltitudeBins(self.bin_ft, self.top_ft)  # validates
        _ = self.speed_params  # validates the variances

    def to_json(self) -> dict[str, object]:
        """Every value a run uses (the ``"settings"`` of ``viz-app estimate --json``)."""
        out = asdict(self)
        out["nominal"] = list(self.nominal) if self.nominal is not None else None
        return out

    @property
    def bins(self) -> AltitudeBins:
        return AltitudeBins(self.bin_ft, self.top_ft)

    @property
    def speed_params(self) -> WindFilterParams:
        return WindFilterParams(self.r_alt, self.alpha, self.q, self.p0,
                                bias_var=self.bias_var, bias_tau_s=self.bias_tau_s)

    @property
    def direction_params(self) -> WindFilterParams:
        return self.speed_params.scaled(self.direction_scale, wrap=True)


@dataclass(frozen=True)
class ProfileAt:
    """Profiles at several times (rows) on the bins (columns)."""

    t: NDArray[np.float64]
    speed_ms: NDArray[np.float64]
    speed_var: NDArray[np.float64]  # (m/s)²
    direction_deg: NDArray[np.float64]  # FROM, [0, 360)
    direction_var: NDArray[np.float64]  # deg²
    u_ms: NDArray[np.float64]
    v_ms: NDArray[np.float64]
    u_var: NDArray[np.float64]
    v_var: NDArray[np.float64]


@dataclass
class WindEstimate:
    """Both filters of one flight file under one set of settings."""

    settings: WindSettings
    own: OwnTrack
    observations: WindObservations  # the ones the filters used, in time order
    d_nm: NDArray[np.float64]  # their distance to the own track
    runs: dict[str, WindFilterRun]
    unused: dict[str, int] = field(default_factory=dict)
    tuning: Any = None  # core.wind.tuning.TuneResult when the settings were fitted to the file
    defaults: dict[str, object] | None = None  # which kind's defaults were used (CLI)

    @property
    def bins(self) -> AltitudeBins:
        return self.settings.bins

    @property
    def t0(self) -> float:
        return next(iter(self.runs.values())).t0

    @property
    def n_steps(self) -> int:
        return max(r.n_steps for r in self.runs.values())

    def at_seconds(self, k: ArrayLike) -> ProfileAt:
        """The posterior profiles at seconds ``k`` since :attr:`t0`."""
        k = np.atleast_1d(np.asarray(k, dtype=np.int64))
        t = self.t0 + k.astype(float)
        if self.settings.variant == "speed_direction":
            s, s_var = self.runs["speed"].states_at(k)
            d, d_var = self.runs["direction"].states_at(k)
            u, v = uv_from_speed_direction(s, d)
            th = np.radians(d)
            dvr = d_var * (np.pi / 180.0) ** 2
            u_var = np.sin(th) ** 2 * s_var + s**2 * np.cos(th) ** 2 * dvr
            v_var = np.cos(th) ** 2 * s_var + s**2 * np.sin(th) ** 2 * dvr
            return ProfileAt(t, s, s_var, d % 360.0, d_var, u, v, u_var, v_var)
        u, u_var = self.runs["east"].states_at(k)
        v, v_var = self.runs["north"].states_at(k)
        s, d = speed_direction_from_uv(u, v)
        s2 = np.maximum(s**2, 1e-6)
        s_var = (u**2 * u_var + v**2 * v_var) / s2  # first-order propagation
        d_var = (v**2 * u_var + u**2 * v_var) / s2**2 * (180.0 / np.pi) ** 2
        return ProfileAt(t, s, s_var, d, d_var, u, v, u_var, v_var)

    def vector_at(self, t: ArrayLike, alt_ft: ArrayLike
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                             NDArray[np.float64]]:
        """East, north wind (m/s) and their variances at times ``t`` and altitudes ``alt_ft``.

        III.B: linear interpolation between bins at the altitude; in time, the estimate of that
        second (persistence after the last data). Above the top bin the profile is not
        estimated: the top bin's value is given with the initial variance ``p0`` added.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        h = np.broadcast_to(np.asarray(alt_ft, dtype=float), t.shape)
        k = np.maximum(np.floor(t - self.t0), 0).astype(np.int64)
        uniq, inv = np.unique(k, return_inverse=True)
        prof = self.at_seconds(uniq)
        i, w = self.bins.weights(h)

        def pick(a: NDArray[np.float64]) -> NDArray[np.float64]:
            rows = a[inv]
            n = np.arange(len(t))
            return rows[n, i] * (1.0 - w) + rows[n, i + 1] * w

        above = (h > self.bins.altitude_ft[-1]).astype(float) * self.settings.p0
        return (pick(prof.u_ms), pick(prof.v_ms), pick(prof.u_var) + above,
                pick(prof.v_var) + above)

    def vector_for(self, t: ArrayLike, alt_ft: ArrayLike, east_m: ArrayLike, north_m: ArrayLike
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                              NDArray[np.float64]]:
        """:meth:`vector_at` for an aircraft at (``east_m``, ``north_m``), with α·d added to the
        variance of each component at d NM from the own track: eq. 10's growth of a report's
        error with its distance from the track the profile is for, the same distance seen from
        the profile. (In time, P already grows by Q every second after the last update, eq. 12,
        and before the first it is the prior's.) A profile of another airport then weighs next
        to nothing."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        u, v, u_var, v_var = self.vector_at(t, alt_ft)
        d_nm = self.own.distance_nm(np.atleast_1d(np.asarray(east_m, dtype=float)),
                                    np.atleast_1d(np.asarray(north_m, dtype=float)))
        extra = self.settings.alpha * d_nm
        return u, v, u_var + extra, v_var + extra

    def along_path(self, t_now: float, path_alt_ft: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """III.B: the wind along a planned path, from the profile estimated at ``t_now``.

        The paper predicts by persistence: every later point of the path gets the profile of
        now, interpolated at the point's altitude. Keys: speed_ms, speed_var, direction_deg,
        direction_var (FROM), u_ms, v_ms.
        """
        k = max(int(np.floor(t_now - self.t0)), 0)
        p = self.at_seconds([k])
        h = np.asarray(path_alt_ft, dtype=float)
        bins = self.bins
        out = {name: bins.interpolate(getattr(p, name)[0], h)
               for name in ("speed_ms", "speed_var", "direction_var", "u_ms", "v_ms")}
        if self.settings.variant == "speed_direction":
            # interpolate the continuous direction state, then reduce to [0, 360)
            x, _ = self.runs["direction"].states_at(np.array([k]))
            out["direction_deg"] = bins.interpolate(x[0], h) % 360.0
        else:
            out["direction_deg"] = speed_direction_from_uv(out["u_ms"], out["v_ms"])[1]
        return out

    def along_own_track(self, t_now: float) -> dict[str, NDArray[np.float64]]:
        """Airborne mode: the wind along the rest of the own track after ``t_now``.

        Adds the keys t (unix s) and alt_ft of the track points.
        """
        if self.own.t is None or self.own.alt_ft is None:
            raise ValueError("a ground station has no planned path: use along_path")
        later = self.own.t >= t_now
        out = self.along_path(t_now, self.own.alt_ft[later])
        out["t"], out["alt_ft"] = self.own.t[later], self.own.alt_ft[later]
        return out

    def consistency(self) -> dict[str, Consistency]:
        """Per filter (speed/direction, or east/north): NIS mean, share inside 95 %, log-lik."""
        return {name: run.consistency() for name, run in self.runs.items()}

    @property
    def log_likelihood(self) -> float:
        """Innovation log-likelihood of both filters together (what ``--tune-wind`` maximises)."""
        return float(sum(c.log_likelihood for c in self.consistency().values()))

    def report_times(self, every_s: float) -> NDArray[np.int64]:
        """Seconds of the JSON rows: every ``every_s`` from the first observation, and the end.

        Stretches of more than ``EMPTY_GAP_S`` without observations get no rows (the first
        second with observations after one gets a row): a stray report years away from the
        others must not ask for a row per minute of those years.
        """
        last = self.n_steps - 1
        step = max(1, round(every_s))
        k_obs = np.unique(np.concatenate([r.k_steps for r in self.runs.values()]))
        cut = np.flatnonzero(np.diff(k_obs) > EMPTY_GAP_S)
        starts, stops = k_obs[np.r_[0, cut + 1]], k_obs[np.r_[cut, k_obs.size - 1]]
        parts = [np.arange(-(-int(a) // step) * step, int(b) + 1, step, dtype=np.int64)
                 for a, b in zip(starts, stops, strict=True)]
        k = np.unique(np.concatenate([*parts, starts.astype(np.int64), [last]]))
        return k

    def to_json(self, every_s: float = 60.0) -> dict[str, object]:
        """The ``"wind"`` key of ``viz-app estimate --json``."""
        p = self.at_seconds(self.report_times(every_s))
        return {
            "altitude_ft": self.bins.altitude_ft.tolist(),
            "times": p.t.tolist(),
            "speed_ms": np.round(p.speed_ms, 4).tolist(),
            "speed_var": np.round(p.speed_var, 5).tolist(),
            "direction_deg": np.round(p.direction_deg, 3).tolist(),
            "direction_var": np.round(p.direction_var, 4).tolist(),
            "observations_used": len(self.observations),
            "variant": self.settings.variant,
            "own_track": self.own.label,
            "settings": {**self.settings.to_json(), "tuned": bool(self.tuning is not None
                                                                  and self.tuning.ok)},
            **({"tuning": self.tuning.to_json()} if self.tuning is not None else {}),
            **({"noise_defaults": self.defaults} if self.defaults is not None else {}),
            "consistency": {name: c.to_json() for name, c in self.consistency().items()},
        }

    def summary_lines(self) -> list[str]:
        """A readable summary for the terminal."""
        obs = self.observations
        p = self.at_seconds([self.n_steps - 1])
        lines = [
            f"wind: {len(obs)} observations of {len(set(obs.icao24))} aircraft over "
            f"{self.n_steps} s, own track: {self.own.label}, variant: {self.settings.variant}",
        ]
        cons = self.consistency()
        lines.append("  consistency (NIS/m ≈ 1 and 95 % inside when the noise settings fit): "
                     + "; ".join(f"{name} NIS/m {c.nis_mean:.2f}, {100 * c.nis_inside_95:.0f} % "
                                 f"inside, log-lik {c.log_likelihood:.0f}"
                                 for name, c in cons.items()))
        if self.unused:
            lines.append("  not used: " + ", ".join(f"{n} {why}" for why, n in self.unused.items()))
        lines.append("  final profile   alt ft   speed m/s (±2σ)   from deg (±2σ)")
        alts = self.bins.altitude_ft
        for j in range(len(alts) - 1, -1, -max(1, len(alts) // 10)):
            lines.append(f"                {alts[j]:7.0f}   {p.speed_ms[0, j]:6.1f} "
                         f"(±{2 * np.sqrt(p.speed_var[0, j]):4.1f})    "
                         f"{p.direction_deg[0, j]:5.0f} "
                         f"(±{2 * np.sqrt(p.direction_var[0, j]):4.0f})")
        return lines


def initial_state(settings: WindSettings, obs: WindObservations) -> dict[str, NDArray[np.float64]]:
    """x0 of each filter from eq. (1), see the module docstring."""
    alts = settings.bins.altitude_ft
    if settings.nominal is not None:
        v0, h0, d0 = settings.nominal
    else:
        v0, h0, d0 = float(obs.speed_ms[0]), float(obs.alt_ft[0]), float(obs.direction_deg[0])
    speed = power_law(alts, v0, h0)
    if settings.variant == "speed_direction":
        return {"speed": speed, "direction": np.full(len(alts), d0)}
    u0, v0c = uv_from_speed_direction(np.array([1.0]), np.array([d0]))
    return {"east": speed * u0[0], "north": speed * v0c[0]}


def select_observations(flight: Flight, settings: WindSettings, own: OwnTrack,
                        observations: WindObservations | None = None,
                        d_nm: NDArray[np.float64] | None = None
                        ) -> tuple[WindObservations, NDArray[np.float64], dict[str, int]]:
    """The quality-controlled reports inside the bins and the area, their d, and what was not used.

    Raises ValueError when none is left.
    """
    obs_all = observations if observations is not None else wind_observations(flight)
    bins = settings.bins
    unused: dict[str, int] = dict(obs_all.rejected)
    inside = bins.contains(obs_all.alt_ft)
    if (~inside).any():
        unused[f"outside 0-{bins.altitude_ft[-1]:.0f} ft"] = int((~inside).sum())
    d_all = own.distance_nm(obs_all.east_m, obs_all.north_m) if d_nm is None else d_nm
    near = d_all <= settings.max_distance_nm
    if (inside & ~near).any():
        unused[f"farther than {settings.max_distance_nm:g} NM from the own track"] = int(
            (inside & ~near).sum())
    keep = inside & near
    obs = obs_all.subset(keep)
    if len(obs) == 0:
        raise ValueError("no wind observations within the profile's altitudes and area"
                         + (f" ({', '.join(f'{n} {w}' for w, n in unused.items())})"
                            if unused else " (the file has no wind or air-vector columns)"))
    return obs, d_all[keep], unused


def filter_names(settings: WindSettings) -> tuple[str, str]:
    """The two filters of the variant: speed/direction or east/north."""
    return ("speed", "direction") if settings.variant == "speed_direction" else ("east", "north")


def run_filters(settings: WindSettings, obs: WindObservations, d: NDArray[np.float64],
                keep: bool = True) -> tuple[JointRun, list[WindFilterParams]]:
    """Both filters of the variant over the selected reports, in one shared-gain pass."""
    x0 = initial_state(settings, obs)
    names = filter_names(settings)
    if settings.variant == "speed_direction":
        ys = (obs.speed_ms, obs.direction_deg)
        params = [settings.speed_params, settings.direction_params]
        channels = ((1.0, False), (settings.direction_scale, True))
    else:
        ys = (obs.u_ms, obs.v_ms)
        params = [settings.speed_params, settings.speed_params]
        channels = ((1.0, False), (1.0, False))
    # One pass for both: same C and d, variances in proportion, hence the same K (JointRun).
    joint = JointRun(settings.bins, settings.speed_params, obs.t, obs.alt_ft,
                     np.column_stack(ys), d, np.column_stack([x0[n] for n in names]),
                     float(np.floor(obs.t[0])), channels=channels,
                     aircraft=obs.icao24 if settings.bias_var > 0 else None, keep=keep)
    return joint, params


def default_settings(observations: WindObservations) -> WindSettings:
    """The settings of a run given none: R_alt, α, Q and the direction scale of the reports'
    kind (:mod:`core.wind.defaults`), the rest :class:`WindSettings`' own."""
    return with_kind_defaults(WindSettings(), observations)


def estimate_wind(flight: Flight, settings: WindSettings | None = None,
                  own: OwnTrack | None = None,
                  observations: WindObservations | None = None,
                  d_nm: NDArray[np.float64] | None = None) -> WindEstimate:
    """Quality-control the flight's winds and run the filters (raises ValueError without data).

    ``observations`` and their distances ``d_nm`` to ``own`` may be given when already known:
    neither depends on the settings, so a rerun with new settings need not compute them again.
    ``settings`` None: the defaults for the reports' kind (:mod:`core.wind.defaults`).
    """
    if settings is None:
        observations = observations if observations is not None else wind_observations(flight)
        settings = default_settings(observations)
    own = own or ground_station(flight)
    obs, d, unused = select_observations(flight, settings, own, observations, d_nm)
    joint, params = run_filters(settings, obs, d)
    runs = dict(zip(filter_names(settings), WindFilterRun.channels_of(joint, params),
                    strict=True))
    return WindEstimate(settings, own, obs, d, runs, unused)
