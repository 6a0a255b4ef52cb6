"""Reports drawn from the wind filter's own linear-Gaussian model, for consistency and tuning tests.

A true state on the bins starts at N(x0, p0 I) and walks by N(0, q) per bin per second; each
second has 0-3 reports at random altitudes and distances, y = C x_true + N(0, r_alt + α d), and
optionally a per-aircraft AR(1) bias. Only what the model claims is used, so the right settings
must give NIS ≈ 1 (a model-error test needs other data: the Schiphol hour, the terminal-area
scenario).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from core.vectors import speed_direction_from_uv
from core.wind.bins import AltitudeBins
from core.wind.estimate import WindSettings, run_filters
from core.wind.kalman import WindFilterRun
from core.wind.observations import WindObservations
from core.wind.tuning import TuneData


@dataclass(frozen=True)
class SimulatedReports:
    t: NDArray[np.float64]
    alt_ft: NDArray[np.float64]
    y: NDArray[np.float64]
    d_nm: NDArray[np.float64]
    aircraft: NDArray[np.object_]
    x0: NDArray[np.float64]  # the filter's start
    truth: NDArray[np.float64]  # (seconds, n): the true state of every second


def simulate_reports(rng: np.random.Generator, bins: AltitudeBins, seconds: int, r_alt: float,
                     alpha: float, q: float, p0: float = 4.0, bias_var: float = 0.0,
                     bias_tau_s: float = 600.0, visit_s: int = 400) -> SimulatedReports:
    n = bins.n
    x0 = 5.0 + 10.0 * (bins.altitude_ft / bins.altitude_ft[-1]) ** (1 / 7)
    x = x0 + rng.normal(0.0, np.sqrt(p0), n)
    truth = np.empty((seconds, n))
    phi = np.exp(-1.0 / bias_tau_s)
    bias = np.zeros(3)
    t, alt, y, d, ac = [], [], [], [], []
    for k in range(seconds):
        x = x + rng.normal(0.0, np.sqrt(q), n)
        truth[k] = x
        slot_visit = k // visit_s
        if k % visit_s == 0:
            bias = rng.normal(0.0, np.sqrt(bias_var), 3) if bias_var > 0 else np.zeros(3)
        elif bias_var > 0:
            bias = phi * bias + rng.normal(0.0, np.sqrt(bias_var * (1 - phi**2)), 3)
        for _ in range(rng.choice([0, 1, 1, 2, 3])):
            a = int(rng.integers(0, 3))
            h = rng.uniform(0, bins.altitude_ft[-1])
            dist = rng.uniform(0, 20)
            c = bins.c_matrix([h])[0]
            t.append(k + rng.uniform(0, 0.999))
            alt.append(h)
            d.append(dist)
            ac.append(f"a{a}-{slot_visit}")
            y.append(c @ x + bias[a] + rng.normal(0.0, np.sqrt(r_alt + alpha * dist)))
    order = np.argsort(t, kind="stable")
    arr = [np.asarray(v)[order] for v in (t, alt, y, d)]
    return SimulatedReports(*arr, np.asarray(ac, dtype=object)[order], x0, truth)


# --- east and north components of reports with the model's white noise (tuning tests) -------

BINS_TOP = 5000.0
TRUE = {"r_alt": 2.25, "alpha": 0.2, "q": 0.004}  # 1.5 m/s on the own track, as in paper IV.B


def simulated_components(seed: int, seconds: int = 1800, derived: bool = True,
                         **kw: float) -> tuple[TuneData, SimulatedReports, SimulatedReports]:
    """East and north components drawn independently from the model with the TRUE noise
    (``derived``: the reports' kind, Mode-S-derived or reported)."""
    rng = np.random.default_rng(seed)
    settings = WindSettings(top_ft=BINS_TOP, variant="components")
    east = simulate_reports(rng, settings.bins, seconds, **TRUE, **kw)
    north = simulate_reports(np.random.default_rng(seed + 1000), settings.bins, seconds, **TRUE,
                             **kw)
    # north on the same reports: redraw its values at east's times and altitudes
    rng2 = np.random.default_rng(seed + 2000)
    k = np.floor(east.t).astype(int)
    c = settings.bins.c_matrix(east.alt_ft)
    v = np.einsum("ij,ij->i", c, north.truth[k]) + rng2.normal(
        0.0, np.sqrt(TRUE["r_alt"] + TRUE["alpha"] * east.d_nm))
    u = east.y
    speed, direction = speed_direction_from_uv(u, v)
    m = len(u)
    obs = WindObservations(east.t, east.aircraft, east.alt_ft, np.zeros(m), np.zeros(m), speed,
                           direction, u, v, np.full(m, derived))
    return TuneData(obs, east.d_nm), east, north


def profile_rms(settings: WindSettings, data: TuneData, east: SimulatedReports,
                north: SimulatedReports) -> float:
    """RMS over all seconds and bins of the estimate against the true components."""
    joint, params = run_filters(settings, data.obs, data.d_nm)
    runs = WindFilterRun.channels_of(joint, params)
    k = np.arange(len(east.truth))
    err = [runs[0].states_at(k)[0] - east.truth, runs[1].states_at(k)[0] - north.truth]
    return float(np.sqrt(np.mean(np.square(err))))
