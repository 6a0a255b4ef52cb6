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

from core.wind.bins import AltitudeBins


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
