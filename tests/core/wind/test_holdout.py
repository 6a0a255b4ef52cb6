"""On the real Schiphol hour the filter predicts held-out aircraft better than the baselines."""

from __future__ import annotations

import numpy as np

from core.wind.evaluation import holdout


def test_filter_beats_power_law_and_persistence_on_real_data(schiphol_flight):
    # Splits 3-5: the defaults were chosen on splits 0-2 (docs/models/wind.md), so these are out of
    # sample.
    results = [holdout(schiphol_flight, seed=s) for s in (3, 4, 5)]
    assert all(r.n_reports > 100 for r in results)

    def mean(method, what):
        return np.mean([r.rms[method][what] for r in results])

    for what in ("speed", "vector"):
        assert mean("filter", what) < mean("power law", what)
        assert mean("filter", what) < mean("persistence", what)
    assert mean("filter", "direction") < mean("persistence", "direction")
    assert mean("filter", "vector") < 6.0  # m/s, sanity bound on the absolute error
