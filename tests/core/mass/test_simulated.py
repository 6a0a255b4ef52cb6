"""The mass filter against climbs flown with openap's own physics (not the filter's tables).

CI-sized: 10k particles, 130-s climbs; the full grid and 100k particles are
``scripts/evaluate_mass.py`` (table in docs/models/mass.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import ParameterError
from core.mass import estimate_mass
from core.mass.dynamics import Conditions, PointMassState, acceleration
from core.mass.performance import performance
from core.mass.simulate import OpenapPhysics, simulate_climb
from core.mass.whole_climb import combine, fuel_burnt_kg, reference_row
from core.units import FPM, FT, G0, KT
from scripts.evaluate_mass import (
    SIM_CASES,
    SIM_THRUST_ERROR,
    SimCase,
    evaluate_sim,
    markdown,
    run,
    simulate_case,
    summary,
)

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo

PARTICLES = 10_000
# each type: climb-rate hold at ISA with NAC and at ISA+15 without; CAS hold the other way
CI_CASES = [c for c in SIM_CASES if not c.mismatch and "take-off" not in c.name
            and c.duration_s is None  # the whole climbs: tests/core/mass/test_climb_posterior.py
            and (("ft/min" in c.name and c.name.endswith(("ISA, NAC", "ISA+15, no NAC")))
                 or ("CAS hold" in c.name and c.name.endswith(("ISA, no NAC", "ISA+15, NAC"))))]


@pytest.mark.parametrize("typecode, mass", [("B737", 60000.0), ("A320", 66000.0),
                                            ("C550", 6000.0)])
@pytest.mark.parametrize("dT", [0.0, 15.0])
def test_filter_model_is_openap_physics_to_a_thousandth(typecode: str, mass: float,
                                                        dT: float) -> None:
    """The filter's tables against the simulator's openap calls, same state, same day."""
    perf, physics = performance(typecode), OpenapPhysics(typecode)
    z, va, vz = 7000 * FT, 250 * KT, 2200 * FPM
    v = float(np.hypot(va, vz))
    a_sim = ((0.96 * physics.max_thrust(v, z, vz, dT) - physics.drag_force(mass, v, z, vz, dT))
             / mass - G0 * vz / v)

    def one(x: float) -> np.ndarray:
        return np.array([x])

    s = PointMassState(mass_kg=one(mass), eta=one(0.96), x_m=one(0.0), y_m=one(0.0),
                       z_m=one(z), vax_ms=one(0.0), vay_ms=one(va), vz_ms=one(vz),
                       vwx_ms=one(0.0), vwy_ms=one(0.0))
    _, a_filter = acceleration(s, perf, Conditions(dT_k=dT))
    assert a_filter[0] == pytest.approx(a_sim, abs=3e-3)  # lift m g vs m g cos γ
    if dT:  # without the temperature the model is off by far more
        _, a_isa = acceleration(s, perf, Conditions())
        assert abs(a_isa[0] - a_sim) > 5 * abs(a_filter[0] - a_sim)


def test_a_variant_wing_changes_the_drag_as_its_polar_says() -> None:
    """The Model 550's 30.0 m² on openap's C550 (31.83 m², the S550's): drag = q S cd0 +
    k' L²/(q S) with k' = k S/S_openap (the same span), worked out here from openap's polar."""
    import openap

    base, variant = OpenapPhysics("C550"), OpenapPhysics("C550", wing_area_m2=30.0)
    polar, s0 = openap.Drag("c550").polar["clean"], float(performance("C550").wing_area_m2)
    mass, v, z = 6000.0, 190 * KT, 3000 * FT
    q = 0.5 * float(openap.aero.density(z)) * v * v
    for physics, area in ((base, s0), (variant, 30.0)):
        k = polar["k"] * area / s0
        expected = q * area * polar["cd0"] + k * (mass * G0) ** 2 / (q * area)
        assert physics.drag_force(mass, v, z, 0.0, 0.0) == pytest.approx(expected, rel=1e-5)
    assert variant.drag_force(mass, v, z, 0.0, 0.0) < 0.97 * base.drag_force(mass, v, z, 0.0, 0.0)
    frame = simulate_climb("C550", 6000.0, 0.97, duration_s=20, start_alt_ft=3000.0,
                           start_tas_kt=190.0, hold="speed", wing_area_m2=30.0, noise_scale=0.0)
    same = simulate_climb("C550", 6000.0, 0.97, duration_s=20, start_alt_ft=3000.0,
                          start_tas_kt=190.0, hold="speed", noise_scale=0.0)
    assert frame["altitude"].iloc[-1] > same["altitude"].iloc[-1]  # less drag: climbs faster
    with pytest.raises(ParameterError, match="not a variant"):
        simulate_climb("C550", 6000.0, 0.97, wing_area_m2=100.0)


@pytest.fixture(scope="module")
def ci_rows():
    assert len(CI_CASES) == 12
    return evaluate_sim(CI_CASES, PARTICLES, 0, SIM_THRUST_ERROR)


def test_b737_a320_c550_climbs_covered_by_two_sigma(ci_rows) -> None:
    """12 climbs at 1,500–3,000 ft/min or CAS hold, ISA / ISA+15, with / without NACp/NACv.

    One seed per climb, so each row is a draw (another CPU's exp/log rounding changes which
    particles survive): the 12 rows are judged together. Measured over seeds 0–19 with
    numpy's default and its baseline SIMD kernels (40 sets of 12): 10–12 covered, mean |error|
    1.8–3.7 %, the largest error 4–17 % (C550 CAS hold, ISA+15); resampling the rows of those
    runs, ≤ 8 covered, a mean ≥ 5 % or three rows beyond 10 % each come up less than once in
    2,000 sets."""
    assert len(ci_rows) == 12
    climb_rates = [c.options.get("climb_rate_fpm") for c in CI_CASES if "ft/min" in c.name]
    assert min(climb_rates) >= 1500 and max(climb_rates) <= 3000
    errors = np.abs([r.error_pct for r in ci_rows])
    rows = [(r.case, round(r.error_pct, 1), r.covered) for r in ci_rows]
    assert sum(r.covered for r in ci_rows) >= 9, rows
    assert errors.mean() < 5.0, rows
    assert np.sum(errors > 10.0) <= 2, rows


def test_hot_day_with_temperature_as_close_as_isa(ci_rows) -> None:
    """Hot-day rows no further off than ISA rows. Measured (as above): mean |error| ISA+15
    minus ISA −1.1 to +3.6 points per set of 12 (pooled: 3.1 % against 2.7 %), beyond +5 less
    than once in 10,000 resampled sets. One seed per climb cannot tell the temperature's part
    (without the temperature column the ISA+15 rows are as close, 2.7 % over seeds 0–3): that
    is test_filter_model_is_openap_physics_to_a_thousandth's."""
    by_type: dict[str, list[float]] = {}
    for r in ci_rows:
        by_type.setdefault(("hot" if "ISA+15" in r.case else "isa"), []).append(
            abs(r.error_pct))
    assert np.mean(by_type["hot"]) <= np.mean(by_type["isa"]) + 5.0, by_type


def test_evaluation_table_and_summary(ci_rows) -> None:
    table = markdown(ci_rows[:2])
    assert table.count("\n") == 3 and "| longest (119 s) |" in table
    assert "longest: 12 runs" in summary(ci_rows)


def test_engines_stronger_than_openap_are_covered_by_sigma_t() -> None:
    """Model mismatch on purpose (+8 % thrust): σ_T = 0 reports a spread the truth is outside
    of; the default σ_T widens it to cover the truth (50k particles: at 10k the cloud along
    the m–η ridge is too thin to show its true width). One seed is a draw: measured over seeds
    0–19 with numpy's default and its baseline SIMD kernels (40 runs), σ_T = 0 is 9.3–13.3 %
    light and 3.1–4.8 σ off, σ_T = 0.10 covers the truth in every run (within 1.9 σ) with a
    σ 1.8–3.2 times as wide (under 2× in 4 of the 40, so 1.5× is asked)."""
    case = SimCase("mismatch", "B737", 60000.0, 0.95,
                   {"start_alt_ft": 7000.0, "start_tas_kt": 280.0, "climb_rate_fpm": 2500.0,
                    "thrust_factor": 1.08, "fuel_burn": True})
    flight = simulate_case(case)
    exact = run("mismatch", flight, "longest", 50_000, 0, 0.0)
    honest = run("mismatch", flight, "longest", 50_000, 0, 0.10)
    assert exact is not None and honest is not None
    assert not exact.covered and exact.error_pct < -3.0  # stronger engines look lighter
    assert honest.covered and honest.std_kg > 1.5 * exact.std_kg


def test_takeoff_segment_with_takeoff_thrust_and_flaps() -> None:
    """The take-off physics (thrust table, flap polar) at full thrust, with eq. 27's prior,
    which holds for this flight; the reduced-thrust prior is tests/core/test_mass_takeoff_prior.
    """
    case = next(c for c in SIM_CASES if c.name == "A320 take-off, ISA, NAC")
    est = estimate_mass(simulate_case(case), particles=PARTICLES, seed=0,
                        thrust_error=SIM_THRUST_ERROR, segment_choice="takeoff",
                        takeoff_eta_floor=None)
    assert est.truth_mass_kg is not None and est.segment_choice == "takeoff"
    assert abs(est.mass_kg - est.truth_mass_kg) <= 2 * est.mass_std_kg
    assert abs(est.mass_kg / est.truth_mass_kg - 1) < 0.05
    assert 15 <= est.segment[1] - est.segment[0] <= 30


def test_simulated_fuel_burn_matches_openap_fuel_flow(tmp_path) -> None:
    frame = simulate_climb("A320", 66000.0, 0.97, duration_s=120, start_alt_ft=8000.0,
                           climb_rate_fpm=2500.0, start_tas_kt=280.0, fuel_burn=True)
    path = tmp_path / "burn.csv"
    frame.to_csv(path, index=False)
    from core.flight import load_flight
    from core.mass.segment import per_second

    sec, _ = per_second(load_flight(path), frame["icao24"].iloc[0])
    burnt = frame["mass"].iloc[0] - frame["mass"].iloc[-1]
    assert 50.0 < burnt < 400.0  # ~1.3 kg/s for two minutes of climb
    estimated = fuel_burnt_kg("A320", sec, 0, len(sec) - 1, 66000.0)
    assert estimated == pytest.approx(burnt, rel=0.25)  # enroute (drag) vs at_thrust


def test_whole_climb_fuel_against_the_recorded_a320() -> None:
    """openap FuelFlow along the recorded climb against its recorded weight loss."""
    from core.flight import load_flight
    from core.mass.segment import per_second
    from tests.conftest import SAMPLES

    path = SAMPLES / "climb_fuelflow_a320.csv"

    sec, _ = per_second(load_flight(path), "a320ff")
    ref = reference_row(sec)
    end = len(sec) - 200
    recorded = float(sec["mass"].iloc[ref] - sec["mass"].iloc[end])
    assert recorded > 1500.0
    assert fuel_burnt_kg("A320", sec, ref, end, 68000.0) == pytest.approx(recorded, rel=0.1)


def test_combine_is_inverse_variance_with_a_correlated_spread() -> None:
    mean, std = combine(np.array([60000.0, 62000.0]), np.array([1000.0, 2000.0]))
    assert mean == pytest.approx((60000 / 1e6 + 62000 / 4e6) / (1 / 1e6 + 1 / 4e6))
    scatter = 0.8 * (60000 - mean) ** 2 + 0.2 * (62000 - mean) ** 2
    assert std == pytest.approx(np.hypot(1000 * 0.8 + 2000 * 0.2, np.sqrt(scatter)))
    assert combine(np.array([60000.0, 60000.0]), np.array([1000.0, 1000.0]))[1] == 1000.0


def test_combine_does_not_let_a_collapsed_piece_carry_the_whole() -> None:
    """Pieces that disagree beyond their σ get a between-piece variance τ² (DerSimonian–Laird):
    by hand, 60,000 ± 1,000 and 66,000 ± 1,000 give Q = 18, τ² = 1.7e7, equal weights, so
    63,000 ± √(1,000² + 3,000²); one collapsed piece (±300 kg, 10 t off) among seven that
    agree no longer pulls the mean to itself (inverse-variance weights: 69,757 ± 1,586 kg)."""
    mean, std = combine(np.array([60000.0, 66000.0]), np.array([1000.0, 1000.0]))
    assert mean == pytest.approx(63000.0) and std == pytest.approx(np.sqrt(1e7))
    masses = np.array([70000.0] + [60000.0 + d for d in (-800, -400, 0, 200, 400, 600, 900)])
    stds = np.array([300.0] + [5000.0] * 7)
    mean, std = combine(masses, stds)
    assert abs(mean - 60000.0) < 2500.0 and std > 3000.0  # 62,054 ± 5,675 kg
    assert abs(mean - 60000.0) <= 2.0 * std


def test_temperature_column_reaches_the_filter(tmp_path) -> None:
    """ISA+15 in the CSV's temperature column: dT ≈ 15 K per observation, source named;
    a nonsense temperature row is dropped and counted."""
    from core.flight import load_flight
    from core.mass.segment import climb_segment

    frame = simulate_climb("B737", 60000.0, 0.96, duration_s=60, dT_k=15.0,
                           temperature_column=True)
    frame.loc[3, "temperature"] = 400.0  # °C: not a temperature
    path = tmp_path / "hot.csv"
    frame.to_csv(path, index=False)
    flight = load_flight(path)
    assert sum(n for why, n in flight.dropped.items() if "temperature" in why) == 1
    seg = climb_segment(flight, "5ab737")
    assert seg.temperature_source == "temperature column"
    dT = np.array([o.dT_k for o in seg.observations])
    assert np.allclose(dT, 15.0, atol=0.2)  # σ_z 7.5 m of altitude noise: 0.05 K
    isa = climb_segment(load_flight(_csv(tmp_path, frame.drop(columns="temperature"))),
                        "5ab737")
    assert isa.temperature_source == "ISA" and isa.observations[0].dT_k == 0.0


def _csv(tmp_path, frame) -> object:
    path = tmp_path / "isa.csv"
    frame.to_csv(path, index=False)
    return path
