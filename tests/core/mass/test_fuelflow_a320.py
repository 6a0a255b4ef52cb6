"""The recorded A320 climb with its weight (traffic's fuelflow_a320 sample), real data."""

from __future__ import annotations

import numpy as np
import pandas as pd

from core.flight import load_flight
from core.mass.estimate import estimate_mass
from core.mass.performance import isa_density, performance
from core.units import FPM, FT, G0, KT
from tests.conftest import SAMPLES

SAMPLE = SAMPLES / "climb_fuelflow_a320.csv"
A320 = performance("A320")


def test_sample_loads_with_recorded_weight() -> None:
    flight = load_flight(SAMPLE)
    fr = flight.frame
    assert flight.aircraft == ["a320ff"] and len(fr) == 1889
    assert A320.oew_kg < fr["mass"].min() < fr["mass"].max() < A320.mtow_kg
    burn = fr["mass"].iloc[0] - fr["mass"].iloc[-1]
    assert 1_000.0 < burn < 4_000.0  # ~31 min of climb burns 2.3 t of fuel


def test_climbs_better_than_openap_max_thrust_below_fl200() -> None:
    """Why the filter underestimates the mass there: at the recorded weight the climb needs
    more than openap's maximum climb thrust (eq. 21 solved for T with the clean drag polar)."""
    df = pd.read_csv(SAMPLE)
    z, vz = df["altitude"].to_numpy() * FT, df["vertical_rate"].to_numpy() * FPM
    va, m = df["tas"].to_numpy() * KT, df["mass"].to_numpy()
    v = np.hypot(va, vz)
    acc = np.gradient(pd.Series(va).rolling(21, center=True).mean().to_numpy())
    q = 0.5 * isa_density(z) * v ** 2 * A320.wing_area_m2
    drag = q * A320.cd0 + A320.k * (m * G0) ** 2 / q  # eq. 24
    ratio = (m * (acc + G0 * vz / v) + drag) / A320.climb_thrust(z, v)
    low = (df["altitude"] > 5000) & (df["altitude"] < 20000)
    assert np.nanmedian(ratio[low]) > 1.05


def test_estimate_within_type_limits() -> None:
    est = estimate_mass(load_flight(SAMPLE), particles=5_000, seed=0)
    assert A320.oew_kg <= est.mass_kg <= A320.mtow_kg
    assert est.truth_mass_kg is not None and est.noise_model == "n3"  # no NACp/NACv: n3
