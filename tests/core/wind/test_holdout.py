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


def test_the_predictive_circle_covers_unseen_aircraft_when_the_noise_is_the_true_one(tmp_path):
    """Reports simulated with 1.5 m/s and 5° of white noise: the filter given that noise holds
    the held-out aircraft's reports inside its 95 % circle about as often (a little more: R is
    taken as the same on both components); with R 50 times too small, far less often."""
    from core import load_flight, write_tma
    from core.wind import WindSettings

    path = tmp_path / "tma.csv"
    write_tma(path, seed=31, wind_noise=(1.5, 5.0))
    flight = load_flight(path)
    true = WindSettings(r_alt=2.25, alpha=0.0, q=0.003, direction_scale=(5.0 / 1.5) ** 2)
    tiny = WindSettings(r_alt=0.05, alpha=0.0, q=1e-5)
    for seed in range(2):
        assert 0.93 <= holdout(flight, true, 0.2, seed).coverage <= 0.999
        assert holdout(flight, tiny, 0.2, seed).coverage < 0.5
