"""Export: the CSV parses back to the estimate's values, the JSON is the CLI's structure."""

from __future__ import annotations

import io
import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from tests.viz_app.mass_fakes import fake_mass_snapshot
from viz_app.tabs.export.formats import CSV_COLUMNS, estimates_csv, estimates_json


@pytest.fixture(scope="module")
def est(schiphol_flight):
    from core.wind.estimate import estimate_wind

    return estimate_wind(schiphol_flight)


def test_csv_wind_rows_are_the_estimate(est) -> None:
    frame = pd.read_csv(io.BytesIO(estimates_csv(est)))
    assert list(frame.columns) == CSV_COLUMNS
    assert set(frame["section"]) == {"wind"}
    k = est.report_times(60.0)
    alts = est.bins.altitude_ft
    assert len(frame) == len(k) * len(alts)
    prof = est.at_seconds(k)
    for col, values in (("speed_ms", prof.speed_ms), ("speed_var", prof.speed_var),
                        ("direction_deg", prof.direction_deg), ("u_ms", prof.u_ms)):
        np.testing.assert_allclose(frame[col].to_numpy().reshape(len(k), len(alts)), values,
                                   rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(frame["altitude_ft"].to_numpy()[: len(alts)], alts)
    np.testing.assert_allclose(frame["t"].to_numpy()[:: len(alts)], est.t0 + k)
    # the JSON's profile rows are the same numbers (rounded there)
    wind = json.loads(estimates_json(est))["wind"]
    np.testing.assert_allclose(frame["speed_ms"].to_numpy().reshape(len(k), -1),
                               wind["speed_ms"], atol=1e-4)


def test_csv_mass_rows_from_snapshots_and_from_an_estimate() -> None:
    rng = np.random.default_rng(11)
    snaps = [fake_mass_snapshot(i == 0, rng, n_shown=50) for i in range(4)]
    frame = pd.read_csv(io.BytesIO(estimates_csv(None, snaps)))
    assert set(frame["section"]) == {"mass"} and len(frame) == 4
    np.testing.assert_allclose(frame["mass_kg"], [s.mass_mean_kg for s in snaps])
    np.testing.assert_allclose(frame["ess"], [s.ess for s in snaps])
    assert frame["altitude_ft"].isna().all()

    hist = {"t": [0.0, 1.0], "mass_kg": [50_000.0, 51_000.5], "mass_std_kg": [9e3, 8e3],
            "eta": [0.9, 0.91], "eta_std": [0.05, 0.04], "ess": [2000.0, 812.0]}
    estimate = SimpleNamespace(history=hist)  # what MassEstimate carries
    frame = pd.read_csv(io.BytesIO(estimates_csv(None, estimate)))
    np.testing.assert_allclose(frame["mass_kg"], hist["mass_kg"])


def test_csv_with_both_sections(est) -> None:
    rng = np.random.default_rng(12)
    snaps = [fake_mass_snapshot(False, rng, n_shown=20) for _ in range(3)]
    frame = pd.read_csv(io.BytesIO(estimates_csv(est, snaps)))
    counts = frame["section"].value_counts()
    assert counts["mass"] == 3
    assert counts["wind"] == len(est.report_times(60.0)) * est.bins.n
    assert pd.read_csv(io.BytesIO(estimates_csv(None))).empty


def test_json_is_the_cli_structure(est) -> None:
    out = json.loads(estimates_json(est))
    assert out == {"wind": json.loads(json.dumps(est.to_json()))}

    class Mass:
        def to_json(self) -> dict:
            return {"mass_kg": 61_000.0, "converged_after_s": None}

    out = json.loads(estimates_json(est, Mass()))
    assert out["mass"] == {"mass_kg": 61_000.0, "converged_after_s": None}
    assert json.loads(estimates_json(None)) == {}


def test_real_mass_estimate_round_trips(tmp_path) -> None:
    from core.flight import load_flight
    from core.mass.estimate import estimate_mass
    from core.mass.simulate import simulate_climb

    path = tmp_path / "climb.csv"
    simulate_climb("B737", 60_000.0, 0.96, duration_s=40, seed=3).to_csv(path, index=False)
    mass = estimate_mass(load_flight(path), particles=1000, noise_model="n2", seed=1)
    out = json.loads(estimates_json(None, mass))
    assert out == {"mass": json.loads(json.dumps(mass.to_json()))}
    frame = pd.read_csv(io.BytesIO(estimates_csv(None, mass)))
    np.testing.assert_allclose(frame["mass_kg"], mass.history["mass_kg"], rtol=1e-9)
    assert frame["mass_kg"].iloc[-1] == pytest.approx(mass.mass_kg)


def test_session_adapters(est, schiphol_flight) -> None:
    """export_csv/export_json(state) as the session's buttons call them."""
    from core.mass import MassSettings
    from core.wind import WindSettings
    from viz_app.tabs.export.formats import SessionState, export_csv, export_json

    rng = np.random.default_rng(13)
    snaps = [fake_mass_snapshot(i == 0, rng, n_shown=20) for i in range(3)]
    state = SessionState(flight=schiphol_flight, wind=est, wind_settings=WindSettings(),
                         time_s=est.t0 + 60.0, mass_snapshots=snaps, target="abc123",
                         mass_settings=MassSettings(noise_model="n2", particles=80))
    out = json.loads(export_json(state))
    assert out["wind"] == json.loads(json.dumps(est.to_json()))
    assert out["settings"]["mass"]["particles"] == 80
    assert out["mass"]["icao24"] == "abc123" and out["mass"]["noise_model"] == "n2"
    assert out["mass"]["particles"] == 80 and out["mass"]["kernel"] == "liu-west"
    assert out["mass"]["mass_kg"] == snaps[-1].mass_mean_kg
    assert out["mass"]["history"]["t"] == [0.0, 0.0, 0.0]  # the fakes share one t
    frame = pd.read_csv(io.BytesIO(export_csv(state)), comment="#")
    assert (frame["section"] == "mass").sum() == 3
    empty = SessionState(flight=schiphol_flight, wind=None, wind_settings=WindSettings(),
                         time_s=est.t0)
    out = json.loads(export_json(empty))
    assert set(out) == {"settings"} and out["settings"]["mass"] is None
