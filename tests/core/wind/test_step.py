"""The wind filter stepped by hand (core.wind.step) equals the fast batch run, second by second."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from core import load_flight
from core.wind import WindSettings, estimate_wind
from core.wind.step import predict, run_by_steps, start_state, update
from tests.conftest import SAMPLES

FIELDS = ("x_prior", "P_prior", "x", "P", "obs", "alt_ft", "y", "d_nm", "C", "y_hat", "e", "R",
          "S", "K")
SECONDS = 900  # the first quarter hour of the terminal-area sample: every kind of second


@pytest.fixture(scope="module")
def estimate():
    return estimate_wind(load_flight(SAMPLES / "sample.csv"), WindSettings(q=0.01, alpha=1.0))


@pytest.mark.parametrize("quantity", ["speed", "direction"])
def test_steps_by_hand_equal_the_batch_run(estimate, quantity: str) -> None:
    run = estimate.runs[quantity]
    params = (estimate.settings.speed_params if quantity == "speed"
              else estimate.settings.direction_params)
    by_hand = run_by_steps(run.bins, params, run.t, run.alt_ft, run.y, run.d_nm, run.x0,
                           run.t0, k_end=SECONDS - 1)
    with_data = 0
    for k, mine in zip(range(SECONDS), by_hand, strict=True):
        batch = run.snapshot(k)
        assert mine.k == batch.k == k and mine.t == batch.t
        for name in FIELDS:
            a, b = getattr(mine, name), getattr(batch, name)
            assert a.shape == b.shape, (k, name)
            scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * scale, err_msg=f"{k} {name}")
        with_data += len(mine.obs) > 0
    assert 100 < with_data < SECONDS  # seconds with reports and seconds without were compared


def test_predict_and_update_are_pure(estimate) -> None:
    run = estimate.runs["speed"]
    p = estimate.settings.speed_params
    s0 = start_state(run.bins, p, run.x0, run.t0)
    s1 = predict(s0, p, 3)
    assert s1.k == 3 and np.allclose(np.diag(s1.P), p.p0 + 4 * p.q)  # seconds 0..3 of Q
    lo = 0
    hi = next(i for i, t in enumerate(run.t) if t >= run.t[0] + 1)
    before = s1.x.copy(), s1.P.copy()
    s2, snap = update(s1, run.bins, p, run.alt_ft[lo:hi], run.y[lo:hi], run.d_nm[lo:hi])
    assert np.array_equal(s1.x, before[0]) and np.array_equal(s1.P, before[1])
    assert not s2.x.flags.writeable and not snap.K.flags.writeable
    # an update never widens P, eq. (16)
    assert np.all(np.diag(s2.P) <= np.diag(s1.P) + 1e-12)
    with pytest.raises(ValueError, match="time must move on"):
        predict(s2, p, 3)


def test_a_second_without_reports_keeps_the_prior(estimate) -> None:
    run = estimate.runs["speed"]
    p = estimate.settings.speed_params
    s = predict(start_state(run.bins, p, run.x0), p, 0)
    same, snap = update(s, run.bins, p, [], [], [])
    assert same is s and snap.K.shape == (run.bins.n, 0)
    first = list(itertools.islice(run_by_steps(run.bins, p, run.t, run.alt_ft, run.y,
                                               run.d_nm, run.x0, run.t0), 1))
    assert len(first) == 1
