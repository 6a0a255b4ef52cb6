"""A bias per aircraft in view, estimated with the wind (beyond the paper, off by default).

A wind derived from Mode-S (ground vector − air vector, paper Fig. 1) inherits the errors of the
aircraft's own airspeed and heading: offsets that stay for minutes, not noise that is new every
second. The paper's filter treats each report as independent, so an aircraft that sends three
reports a second for ten minutes pulls the profile toward its own offset. This option models the
offset instead:

    y = C x + b_a + v,   b_a(k + g) = φ^g b_a(k) + w,   φ = exp(−1/τ),   Var b_a = σ_b²

one state b_a per aircraft visit (in the unit of the filter's channel: m/s for speed or a
component, deg for direction with the direction scale), with an AR(1) correlation time τ
(``bias_tau_s``) and stationary variance σ_b² (``bias_var``, zero mean: the aircraft agree on
average). The profile is what they share; a held-out aircraft's own offset is unknown and not
predicted.

A visit is an aircraft's run of reports with no gap longer than :data:`VISIT_GAP_S`; a later visit
of the same address is another flight with its own bias. States are kept only while a visit
lasts: visits share *slots* (greedy interval colouring), so the state has as many bias slots as
visits ever overlap (7 in the Schiphol hour), and a slot taken over by a new visit is reset to
the prior (mean 0, variance σ_b², no correlation).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import NDArray

VISIT_GAP_S = 1800.0


@dataclass(frozen=True)
class BiasSlots:
    slot: NDArray[np.intp]  # bias slot of each observation
    n_slots: int
    resets: dict[int, list[int]] = field(default_factory=dict)  # update step -> slots to reset

    @classmethod
    def assign(cls, aircraft: NDArray[np.object_], t: NDArray[np.float64],
               k_obs: NDArray[np.int64], k_steps: NDArray[np.int64],
               gap_s: float = VISIT_GAP_S) -> BiasSlots:
        """Slots for observations of ``aircraft`` at times ``t`` in seconds ``k_obs``.

        ``k_steps`` are the run's seconds with data (sorted); resets are keyed by their index.
        """
        codes, _ = pd.factorize(pd.Series(aircraft, dtype=object))
        order = np.lexsort((t, codes))
        c, ts = codes[order], t[order]
        new = np.ones(len(t), dtype=bool)
        new[1:] = (c[1:] != c[:-1]) | (np.diff(ts) > gap_s)
        visit_sorted = np.cumsum(new) - 1
        visit = np.empty(len(t), dtype=np.intp)
        visit[order] = visit_sorted
        n_visits = int(visit_sorted[-1]) + 1 if len(t) else 0
        step = np.searchsorted(k_steps, k_obs)
        first = np.full(n_visits, np.iinfo(np.int64).max)
        last = np.full(n_visits, -1)
        np.minimum.at(first, visit, step)
        np.maximum.at(last, visit, step)
        busy: list[tuple[int, int]] = []  # (last step, slot) of the visits in progress
        free: list[int] = []
        used: set[int] = set()
        slot_of = np.empty(n_visits, dtype=np.intp)
        resets: dict[int, list[int]] = {}
        n_slots = 0
        for v in np.argsort(first, kind="stable"):
            while busy and busy[0][0] < first[v]:
                heapq.heappush(free, heapq.heappop(busy)[1])
            if free:
                s = heapq.heappop(free)
            else:
                s, n_slots = n_slots, n_slots + 1
            if s in used:
                resets.setdefault(int(first[v]), []).append(s)
            used.add(s)
            slot_of[v] = s
            heapq.heappush(busy, (int(last[v]), s))
        return cls(slot_of[visit], n_slots, resets)

    def predict(self, M: NDArray[np.float64], n: int, gap: int, step: int, var: float,
                tau_s: float) -> None:
        """Propagate the bias block of ``M = [P | −X]`` over ``gap`` seconds, then reset slots.

        P ← A P Aᵀ + Q_b with A = diag(1 (bins), φ^gap (biases)) and Q_b = σ_b²(1 − φ^2gap) on the
        bias diagonal; the bins' own Q is added by the caller (eq. 12).
        """
        N = n + self.n_slots
        a = float(np.exp(-gap / tau_s))
        if a != 1.0:
            M[n:N] *= a  # bias rows of P and the bias states
            M[:, n:N] *= a  # bias columns of P: the bias block gets a²
            idx = np.arange(n, N)
            M[idx, idx] += var * (1.0 - a * a)
        for s in self.resets.get(step, ()):
            j = n + s
            M[j] = 0.0
            M[:N, j] = 0.0
            M[j, j] = var
