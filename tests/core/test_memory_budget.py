"""The memory budget per row (core.limits.BYTES_PER_ROW) on small versions of the large-input
shapes: the stages whose memory grows with the rows (reading, cleaning, the wind filter, the
mass target search and its segment table) stay under it. ``benchmarks/bench_large_input.py``
measures the whole command's resident peak on 10⁶ and 10⁷ rows."""

from __future__ import annotations

import tracemalloc

import pytest

from benchmarks.bench_large_input import SHAPES, write_traffic
from core.flight import load_flight
from core.limits import BYTES_PER_ROW
from core.mass.segment import per_second
from core.mass.target import pick_target
from core.wind.estimate import estimate_wind

ROWS = 50_000


@pytest.mark.parametrize("shape", ["wind reports only", "full state vectors"])
def test_the_stages_keep_to_the_budget_per_row(tmp_path, shape):
    per_aircraft, columns = SHAPES[shape]
    # aircraft in view at once as in 10⁶ rows (their start times spread over an hour)
    path = tmp_path / "traffic.csv"
    write_traffic(path, ROWS, per_aircraft=per_aircraft // 4, columns=columns)
    pick_target(load_flight(path))  # the aircraft models it asks about: a fixed cost, not a row's
    tracemalloc.start()
    try:
        flight = load_flight(path)
        estimate = estimate_wind(flight)
        target = pick_target(flight)
        if target is not None:
            per_second(flight, target)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert estimate.n_steps > 0 and len(flight.frame) == ROWS
    print(f"{shape}: {peak / ROWS:.0f} bytes a row")
    assert peak / ROWS < BYTES_PER_ROW, f"{peak / ROWS:.0f} bytes a row"
