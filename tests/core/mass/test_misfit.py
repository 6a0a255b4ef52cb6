"""The misfit rule (core.mass.misfit): a hand-worked case, and on simulated climbs that the
model fits it stays silent while the same climbs with their ground speed in km/h, or under a
noise model too small for them (n1 on Σn3 data), are named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from core import load_flight
from core.mass import (
    MISFIT_INSIDE,
    NotApplicable,
    StepConsistency,
    misfit_of,
    prepare_mass_run,
    run_prepared,
)
from core.mass.misfit import MIN_JUDGED
from core.mass.simulate import simulate_climb
from scripts.evaluate_in_air import START_TAS_KT, prior_case


def _steps(inside: list[int], observed: int = 5, steps: int = 10) -> list[StepConsistency]:
    """``steps`` steps with ``observed`` components seen (the rest NaN); component j inside in
    ``inside[j]`` of the steps (PIT 0.5), outside (PIT 0.99) in the others."""
    out = []
    for k in range(steps):
        pit = np.full(8, np.nan)
        for j in range(observed):
            pit[j] = 0.5 if k < inside[j] else 0.99
        out.append(StepConsistency(pit=pit))
    return out


def test_rule_on_a_hand_worked_case() -> None:
    # 50 components: altitude (j 2) inside 2 of 10, east position 6 of 10, the rest 10 of 10
    m = misfit_of(_steps([6, 10, 2, 10, 10]))
    assert m.judged == 50 and m.inside == pytest.approx(38 / 50) and m.misfit
    assert m.by_observable == {"x_m": 0.6, "y_m": 1.0, "z_m": 0.2, "vgx_ms": 1.0, "vgy_ms": 1.0}
    assert m.worst() == [("z_m", 0.2), ("x_m", 0.6)]
    assert "76 % of observations" in m.note() and "altitude 20 %, east position 60 %" in m.note()
    assert "(76 % inside, altitude 20 %), so the ± is too narrow" in m.short()
    ok = misfit_of(_steps([9, 10, 9, 10, 9]))  # 47 of 50 inside
    assert not ok.misfit and ok.note() == ok.short() == "" and ok.worst() == []
    edge = misfit_of(_steps([round(MISFIT_INSIDE * 20)] * 5, steps=20))  # at the threshold
    assert edge.inside == pytest.approx(MISFIT_INSIDE) and not edge.misfit
    few = misfit_of(_steps([0, 0, 0], observed=3, steps=(MIN_JUDGED - 1) // 3))  # under 40
    assert few.inside == 0.0 and not few.misfit
    assert not misfit_of([]).misfit and misfit_of([StepConsistency()]).inside is None


TYPES = ("B737", "A320", "C550", "A332", "E190")
PARTICLES = 20_000  # under n1 at 4,000, a cloud too thin for a draw far in τ's tail misfits
NOISES = ("n1", "n2", "n3")


def _climbs(tmp_path: Path, count: int, seed: int) -> list[tuple[Path, str]]:
    """Climbs drawn from the posterior's prior (types and noise models in turn), 150 s each,
    first seen 1,500-3,000 ft up, those with a straight climb to fly: (file, its noise
    model)."""
    rng = np.random.default_rng(seed)
    out: list[tuple[Path, str]] = []
    for k in range(3 * count):
        if len(out) == count:
            break
        case = prior_case(rng, TYPES[k % len(TYPES)], NOISES[k % len(NOISES)])
        frame = simulate_climb(case.typecode, case.mass_kg, case.eta, noise=case.noise,
                               seed=case.seed, duration_s=150, start_alt_ft=case.start_alt_ft,
                               start_tas_kt=START_TAS_KT.get(case.typecode, 200.0),
                               hold="speed", dT_k=15.0, temperature_column=True,
                               thrust_factor=case.thrust_factor)
        path = tmp_path / f"climb{k}.csv"
        frame.to_csv(path, index=False)
        try:
            prepare_mass_run(load_flight(path))
        except NotApplicable:  # an engine too weak to climb, or too short a climb
            continue
        out.append((path, case.noise))
    return out


def _misfit(path: Path, seed: int, **changes: object) -> float:
    """The share inside, negative when the rule says misfit."""
    est = run_prepared(prepare_mass_run(load_flight(path), particles=PARTICLES, seed=seed,
                                        **changes))
    assert est.misfit is not None and est.misfit.inside is not None
    return -est.misfit.inside if est.misfit.misfit else est.misfit.inside


def _km_h(path: Path) -> Path:
    """The same file with its ground speed in km/h under the groundspeed column (kt)."""
    frame = pd.read_csv(path)
    frame["groundspeed"] *= 1.852
    out = path.with_name(f"km_h_{path.name}")
    frame.to_csv(out, index=False)
    return out


@pytest.mark.slow
@pytest.mark.montecarlo
@pytest.mark.parametrize("seed", [3, 4])
def test_silent_where_the_model_fits_and_named_where_it_does_not(tmp_path: Path,
                                                                 seed: int) -> None:
    climbs = _climbs(tmp_path, 10, seed)
    fits = [_misfit(p, seed) for p, _ in climbs]  # noise model from the file's NACs
    assert min(fits) > MISFIT_INSIDE, fits  # none named (measured 0.90-0.98, seeds 3-6)
    km_h = [_misfit(_km_h(p), seed) for p, _ in climbs[:4]]
    assert all(x < 0 for x in km_h), km_h
    narrow = [_misfit(p, seed, noise_model="n1") for p, noise in climbs if noise == "n3"]
    assert narrow and all(x < 0 for x in narrow), narrow
