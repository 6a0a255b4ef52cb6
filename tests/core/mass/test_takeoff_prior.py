"""The take-off segment's thrust-setting prior: reduced take-off thrust instead of eq. 27."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from core import load_flight
from core.errors import ParameterError
from core.mass import (
    REDUCED_TAKEOFF_FLOOR,
    MassSettings,
    estimate_mass,
    eta_min,
    fused,
    simulate_climb,
)
from core.mass.dynamics import Conditions
from core.mass.filter import FilterParams, propagate_weigh
from core.mass.noise import NOISE_MODELS
from core.mass.normals import step_key
from core.mass.performance import performance
from core.wind import estimate_wind
from scripts.evaluate_mass import SimCase, _takeoff, simulate_case
from tests.conftest import SAMPLES
from tests.core.mass.conftest import assert_same, cloud

# Claims about particle-filter outcomes, over seeds: `make test-cpu` reruns them with another
# CPU's arithmetic (docs/development.md, "Tests").
pytestmark = pytest.mark.montecarlo

A320 = performance("A320")
MASSES = np.linspace(A320.oew_kg, A320.mtow_kg, 7)


def params(**kw: object) -> FilterParams:
    return replace(FilterParams(perf=A320, noise=NOISE_MODELS["n2"]), **kw)


def test_takeoff_band_is_reduced_thrust_whatever_the_mass() -> None:
    p = params(takeoff_thrust=True, thrust_error=0.10, takeoff_eta_floor=REDUCED_TAKEOFF_FLOOR)
    low, high = p.eta_bounds(MASSES)
    assert np.allclose(low, 0.75 * (1 - 0.25)) and high == pytest.approx(1.25)
    assert np.allclose(p.eta_bounds(MASSES, widened=False)[0], 0.75)
    assert FilterParams(perf=A320, noise=NOISE_MODELS["n2"]).takeoff_eta_floor is None


def test_eq27_kept_on_climbs_at_sigma_t_zero_and_without_a_floor() -> None:
    exact = eta_min(MASSES, A320)
    for p in (params(thrust_error=0.10, takeoff_eta_floor=0.75),
              params(takeoff_thrust=True, thrust_error=0.0, takeoff_eta_floor=0.75),
              params(takeoff_thrust=True, thrust_error=0.10)):
        widen = 2.5 * p.thrust_error
        low, high = p.eta_bounds(MASSES)
        assert np.array_equal(low, exact * (1 - widen)) and high == 1 + widen


def test_floor_setting_checked() -> None:
    for bad in (0.0, 1.2, -0.1, True, "0.8"):
        with pytest.raises(ParameterError, match="takeoff_eta_floor"):
            MassSettings(takeoff_eta_floor=bad)  # type: ignore[arg-type]
    assert MassSettings(takeoff_eta_floor=None).takeoff_eta_floor is None


@pytest.mark.skipif(not fused.AVAILABLE, reason="numba not installed")
def test_compiled_step_keeps_the_takeoff_band_as_numpy() -> None:
    p = params(takeoff_thrust=True, thrust_error=0.10, kernel="paper", takeoff_eta_floor=0.75,
               sigma_kernel_eta=0.2)  # a wide kernel, so that the bounds clip
    cloud_ = cloud(np.random.default_rng(3))
    key = step_key(np.random.default_rng(4))
    y = np.array([0.0, 0.0, 2000.0, 140.0, 10.0, 12.0, 3.0, -2.0])
    var = p.noise.sigmas ** 2
    cond = Conditions(takeoff=True)
    ref = propagate_weigh(cloud_, replace(p, compiled=False), 1.0, cond, key, y, var, None)[:3]
    new = propagate_weigh(cloud_, p, 1.0, cond, key, y, var, None)[:3]
    assert_same(ref, new)
    eta = new[0].eta
    assert eta.min() == pytest.approx(0.75 * 0.75, abs=1e-6)  # clipped at the flat floor
    assert (eta < 0.9 * eta_min(new[0].mass_kg, A320)).any()  # below eq. 27's band


def test_simulator_flies_a_reduced_takeoff_only_on_takeoff() -> None:
    frame = simulate_climb("A320", 66000.0, 0.80, duration_s=10, takeoff=True, flap_deg=10.0,
                           start_alt_ft=0.0, start_tas_kt=160.0, hold="speed")
    assert len(frame) == 11
    with pytest.raises(ParameterError, match=r"eq\. 27"):
        simulate_climb("A320", 66000.0, 0.80, duration_s=10)
    with pytest.raises(ParameterError, match="reduced take-off"):
        simulate_climb("A320", 66000.0, 0.70, duration_s=10, takeoff=True)


def test_reduced_thrust_takeoff_covered_where_eq27_is_confidently_wrong() -> None:
    """An A320 taking off at 80 % of openap's take-off thrust (a flex take-off): eq. 27 forces
    η ≥ 0.95 at 66 t, so the filter takes it for a heavier aircraft; the reduced-thrust prior
    covers the truth. Over ten seeds at 20k particles (one seed's run is a draw): measured with
    numpy's AVX2 kernels and without them, eq. 27's median error +8.4 / +8.6 %, the reduced
    prior covered in 10 of 10 both times, eq. 27's mean |error| 2.1 / 1.9 × the reduced one's."""
    flight = simulate_case(SimCase("flex", "A320", 66000.0, 0.80, _takeoff(160.0)))
    err27, err_red, covered = [], [], 0
    for seed in range(10):
        kw = {"particles": 20_000, "seed": seed, "thrust_error": 0.10,
              "segment_choice": "takeoff"}
        eq27 = estimate_mass(flight, **kw)
        flex = estimate_mass(flight, takeoff_eta_floor=REDUCED_TAKEOFF_FLOOR, **kw)
        assert eq27.truth_mass_kg is not None and flex.truth_mass_kg is not None
        err27.append(eq27.mass_kg / eq27.truth_mass_kg - 1)
        err_red.append(flex.mass_kg / flex.truth_mass_kg - 1)
        covered += abs(flex.mass_kg - flex.truth_mass_kg) <= 2 * flex.mass_std_kg
    assert np.median(err27) > 0.05, err27
    assert covered >= 9, err_red
    assert np.mean(np.abs(err27)) > 1.4 * np.mean(np.abs(err_red)), (err27, err_red)


def test_the_take_off_presets_filter_is_a_draw_from_seed_to_seed() -> None:
    """The reduced-thrust preset's note: at its 10,000 particles the cloud's mass on the
    recorded A320 moves by thousands of kg from seed to seed (seeds 0–4), which is why the
    lesson is read from the segment posterior (test_view_links.py). Measured with numpy's AVX2
    kernels and without them: a spread of 4.7 / 4.5 t over seeds 0–4, a standard deviation of
    2.3 / 3.2 t over seeds 0–9."""
    flight = load_flight(SAMPLES / "climb_fuelflow_a320.csv")
    wind = estimate_wind(flight)
    masses = [estimate_mass(flight, MassSettings(particles=10_000, seed=seed),
                            wind_profile=wind).mass_kg for seed in range(10)]
    assert max(masses[:5]) - min(masses[:5]) > 2_000.0, masses
    assert np.std(masses) > 1_000.0, masses
