"""The per-aircraft bias option against filterpy with one explicit state per aircraft visit."""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from core.wind.aircraft_bias import BiasSlots
from core.wind.bins import AltitudeBins
from core.wind.kalman import WindFilterParams, WindFilterRun
from tests.core.wind.simulation import simulate_reports


def _filterpy_augmented(bins, p, sim):
    """Bins plus one AR(1) bias per aircraft name, never reused, predicted every second."""
    names = sorted(set(sim.aircraft))
    col = {a: bins.n + i for i, a in enumerate(names)}
    dim = bins.n + len(names)
    phi = np.exp(-1.0 / p.bias_tau_s)
    kf = KalmanFilter(dim_x=dim, dim_z=1)
    kf.x = np.concatenate([sim.x0, np.zeros(len(names))]).reshape(-1, 1)
    kf.P = np.diag([p.p0] * bins.n + [p.bias_var] * len(names))
    kf.F = np.diag([1.0] * bins.n + [phi] * len(names))
    kf.Q = np.diag([p.q] * bins.n + [p.bias_var * (1 - phi**2)] * len(names))
    k_obs = np.floor(sim.t).astype(int)
    out = []
    for k in range(k_obs[-1] + 1):
        kf.predict()
        sel = np.flatnonzero(k_obs == k)
        if sel.size:
            H = np.zeros((sel.size, dim))
            H[:, : bins.n] = bins.c_matrix(sim.alt_ft[sel])
            H[np.arange(sel.size), [col[a] for a in sim.aircraft[sel]]] = 1.0
            kf.update(sim.y[sel].reshape(-1, 1), H=H,
                      R=np.diag(p.r_alt + p.alpha * sim.d_nm[sel]))
            out.append((k, kf.x[: bins.n, 0].copy(), kf.P[: bins.n, : bins.n].copy(),
                        kf.log_likelihood))
    return out


@pytest.mark.parametrize("seed", range(2))
def test_equals_filterpy_with_a_state_per_visit(seed):
    rng = np.random.default_rng(seed)
    bins = AltitudeBins(500.0, 3000.0)
    sim = simulate_reports(rng, bins, seconds=240, r_alt=1.0, alpha=0.1, q=0.01, bias_var=4.0,
                           bias_tau_s=100.0, visit_s=60)
    p = WindFilterParams(r_alt=1.5, alpha=0.2, q=0.02, p0=9.0, bias_var=3.0, bias_tau_s=80.0)
    run = WindFilterRun(bins, p, sim.t, sim.alt_ft, sim.y, sim.d_nm, sim.x0, t0=0.0,
                        aircraft=sim.aircraft)
    slots = run.joint.slots
    assert slots is not None and slots.n_slots == 3 and slots.resets  # slots are reused
    ref = _filterpy_augmented(bins, p, sim)
    inn = run.innovations()
    assert [k for k, *_ in ref] == inn.k.tolist()
    for s, (k, x, P, ll) in enumerate(ref):
        snap = run.snapshot(k)
        np.testing.assert_allclose(snap.x, x, atol=1e-9)
        np.testing.assert_allclose(snap.P, P, atol=1e-9)
        assert inn.log_lik[s] == pytest.approx(ll, rel=1e-9)


def test_off_by_default_and_without_aircraft():
    rng = np.random.default_rng(5)
    bins = AltitudeBins(500.0, 3000.0)
    sim = simulate_reports(rng, bins, seconds=60, r_alt=1.0, alpha=0.1, q=0.01)
    plain = WindFilterRun(bins, WindFilterParams(), sim.t, sim.alt_ft, sim.y, sim.d_nm, sim.x0)
    named = WindFilterRun(bins, WindFilterParams(), sim.t, sim.alt_ft, sim.y, sim.d_nm, sim.x0,
                          aircraft=sim.aircraft)
    assert named.joint.slots is None
    np.testing.assert_array_equal(plain.joint.log_lik, named.joint.log_lik)


def test_slots_follow_visits():
    """A visit ends at its last report; a gap over VISIT_GAP_S starts a new visit."""
    ac = np.array(["a", "b", "a", "c", "b", "a"], dtype=object)
    t = np.array([0.0, 1.0, 2.0, 3.0, 5.0, 4000.0])
    k = t.astype(np.int64)
    k_steps = np.unique(k)
    slots = BiasSlots.assign(ac, t, k, k_steps)
    # a: 0-2, b: 1-5, c: 3 (a's slot is free again), a again at 4000 s: a new visit
    assert slots.slot.tolist() == [0, 1, 0, 0, 1, 0]
    assert slots.n_slots == 2
    assert slots.resets == {3: [0], 5: [0]}
