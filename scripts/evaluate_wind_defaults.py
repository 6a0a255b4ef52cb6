"""The defaults for reported (AMDAR-style) winds, against a filter given the true noise.

``python -m scripts.evaluate_wind_defaults``: on simulated reports with a known profile, the
RMS of each setting's profile (the previous second's, at each report) from the truth, and its
ratio to the filter given the true noise. Two simulators:

* the terminal-area hour (``core.scenario_tma``: 13 aircraft, white noise per report of 2 m/s
  and 5°, and of 1.5 m/s and 4°; a profile uniform in space, so the true α is 0);
* the filter's own model (``tests/core/wind/simulation.py``: R_alt 2.25, α 0.2, Q 0.004).

The defaults were chosen on the first three seeds of each (``CHOSEN_ON``); the other seeds
check them.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from core import load_flight, write_tma
from core.wind import (
    NOISE_DEFAULTS,
    WindSettings,
    estimate_wind,
    truth_beside,
    wind_observations,
)
from tests.core.wind.simulation import BINS_TOP, TRUE, profile_rms, simulated_components

CHOSEN_ON = 3
SEEDS = range(1, 7)
NOISES = ((2.0, 5.0), (1.5, 4.0))  # speed m/s, direction deg per report


def tma_rms(path: Path, settings: WindSettings) -> float:
    """Vector RMS (m/s) of the previous second's profile at each report against the truth
    written beside the file (every 60 s, linear in altitude), after the first minute."""
    flight = load_flight(path)
    truth = truth_beside(path)
    assert truth is not None, path
    est = estimate_wind(flight, settings, observations=wind_observations(flight))
    o = est.observations
    late = o.t - est.t0 >= 60.0  # after the first minute's start-up
    t, h = o.t[late], o.alt_ft[late]
    u, v, _, _ = est.vector_at(t - 1.0, h)
    row = np.clip(np.searchsorted(truth.t, t, side="right") - 1, 0, len(truth.t) - 1)
    err = np.empty(len(t))
    for i in np.unique(row):  # the reports of each truth row, at that row's time
        sel = row == i
        err[sel] = truth.vector_error(float(truth.t[i]), h[sel], u[sel], v[sel])
    return float(np.sqrt(np.mean(err**2)))


def main() -> None:
    rows: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for speed, direction in NOISES:
            # the true R and α; the truth drifts smoothly, so Q has no true value: the paper's
            # filter's 0.001 (about 1.9 m/s an hour)
            true = {"r_alt": speed**2, "alpha": 0.0, "q": 0.001}
            for seed in SEEDS:
                path = Path(tmp) / f"tma_{speed}_{seed}.csv"
                write_tma(path, seed=seed, wind_noise=(speed, direction))
                ref = tma_rms(path, WindSettings(**true))
                for name in ("reported", "derived"):
                    ratio = tma_rms(path, WindSettings(**NOISE_DEFAULTS[name].settings())) / ref
                    rows.setdefault(f"tma {speed} m/s {direction}° {name}", []).append(ratio)
    for seed in range(1, 2 * len(SEEDS)):
        data, east, north = simulated_components(seed)
        ref = profile_rms(WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0, **TRUE),
                           data, east, north)
        for name in ("reported", "derived"):
            s = WindSettings(top_ft=BINS_TOP, variant="components", p0=4.0,
                             **NOISE_DEFAULTS[name].settings())
            rows.setdefault(f"model sims {name}", []).append(profile_rms(s, data, east, north)
                                                             / ref)
    print(f"profile RMS / the true-noise filter's (chosen on seeds 1-{CHOSEN_ON}; "
          f"checked on the rest)")
    print(f"{'simulation, defaults':<34}{'chosen on':>12}{'checked on':>14}{'worst':>8}")
    for name, r in rows.items():
        a = np.asarray(r)
        print(f"{name:<34}{a[:CHOSEN_ON].mean():>12.3f}{a[CHOSEN_ON:].mean():>14.3f}"
              f"{a.max():>8.3f}")


if __name__ == "__main__":
    main()
