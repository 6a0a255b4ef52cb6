"""A small MassSnapshot (the real class) with seeded random particles, for panel/lesson tests."""

from __future__ import annotations

import numpy as np

from core.mass.dynamics import STATE_FIELDS, PointMassState
from core.mass.filter import MassSnapshot

T0 = 1_500_000_000.0


def fake_mass_snapshot(initial: bool, rng: np.random.Generator, n_shown: int = 500
                       ) -> MassSnapshot:
    n = 4 * n_shown
    arrays = {f: rng.normal(size=n_shown).astype(np.float32) for f in STATE_FIELDS}
    arrays["mass_kg"] = rng.uniform(40_000, 70_000, n_shown).astype(np.float32)
    arrays["eta"] = rng.uniform(0.85, 1.0, n_shown).astype(np.float32)
    shown = np.arange(0, n, 4)
    if initial:
        logw, anc = np.full(n_shown, -np.log(n)), shown.copy()
    else:
        logw = rng.normal(-np.log(n), 1.0, n_shown)
        anc = np.sort(rng.integers(0, n, n_shown))
    obs = np.array([1.0, 2.0, 2000.0, 140.0, 0.5, 12.0, np.nan, np.nan])
    return MassSnapshot(t=T0 + 3, display_index=shown, particles=PointMassState(**arrays),
                        log_weights=logw, ancestors=anc, ess=float(n if initial else 812.5),
                        n=n, mass_mean_kg=55_000.0, mass_std_kg=4_000.0, eta_mean=0.93,
                        eta_std=0.03, predicted=obs + 0.5, observed=obs)


