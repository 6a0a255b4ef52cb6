"""The terminal-area scenario and sample_flights/sample.csv (core.scenario_tma)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from core.flight import load_flight
from core.geo import to_enu
from core.scenario_tma import (
    GLIDE_FT_PER_NM,
    SCHIPHOL_ARP,
    T0,
    TARGET_ICAO24,
    THRESHOLD_27_ENU_M,
    simulate_tma,
    write_tma,
)
from core.units import KT, NM
from tests.conftest import SAMPLES

SAMPLE = SAMPLES / "sample.csv"
TRUTH = SAMPLES / "sample_wind_truth.csv"


@pytest.fixture(scope="module")
def sample():
    return load_flight(SAMPLE)


def test_same_seed_same_frame_other_seed_differs() -> None:
    a, ta = simulate_tma(seed=3)
    b, tb = simulate_tma(seed=3)
    pd.testing.assert_frame_equal(a, b)
    pd.testing.assert_frame_equal(ta, tb)
    c, _ = simulate_tma(seed=4)
    assert len(c) != len(a) or not np.array_equal(c["latitude"], a["latitude"])


def test_committed_sample_is_the_seed_0_build(tmp_path) -> None:
    """Byte-identical here; elsewhere a last-ulp difference in libm may flip a rounded digit."""
    write_tma(tmp_path / "s.csv", tmp_path / "t.csv", seed=0)
    for new, committed in ((tmp_path / "s.csv", SAMPLE), (tmp_path / "t.csv", TRUTH)):
        if new.read_bytes() == committed.read_bytes():
            continue
        a, b = pd.read_csv(new), pd.read_csv(committed)
        assert a.shape == b.shape and list(a.columns) == list(b.columns)
        num = a.select_dtypes("number").columns
        assert a.drop(columns=num).equals(b.drop(columns=num))
        differ = ~np.isclose(a[num], b[num], rtol=0.0, atol=1e-9, equal_nan=True)
        assert differ.mean() < 1e-3  # a handful of rounding flips at most


def test_sample_loads_without_dropped_rows(sample) -> None:
    assert dict(sample.dropped) == {}
    assert len(sample.frame) == sample.rows_in == len(pd.read_csv(SAMPLE))
    assert 10 <= sample.frame["icao24"].nunique() <= 16
    assert SAMPLE.stat().st_size < 5e6
    t = sample.frame["timestamp"]
    assert t.min() >= T0 and t.max() <= T0 + 3600


def test_ground_is_air_plus_reported_wind_on_every_row(sample) -> None:
    f = sample.frame
    gs, trk = f["groundspeed"].to_numpy(), np.radians(f["track"].to_numpy())
    tas, hdg = f["tas"].to_numpy(), np.radians(f["heading"].to_numpy())
    ws, wd = f["wind_speed"].to_numpy(), np.radians(f["wind_direction"].to_numpy())
    # wind FROM wd blows toward wd + 180°
    ex = gs * np.sin(trk) - tas * np.sin(hdg) + ws * np.sin(wd)
    ny = gs * np.cos(trk) - tas * np.cos(hdg) + ws * np.cos(wd)
    # rounding: 3 speeds at ±0.005 kt, 3 angles at ±0.0005° of ≤ 400 kt
    assert np.all(np.isfinite(ex)) and np.hypot(ex, ny).max() < 0.015 + 3 * 400 * 8.8e-6


def test_target_b737_truth_and_rate(sample) -> None:
    f = sample.frame
    b = f[f["icao24"] == TARGET_ICAO24]
    assert set(b["typecode"]) == {"B737"} and set(b["callsign"]) == {"SIM737"}
    assert np.all(b["mass"] == 60000.0) and np.all(b["thrust_setting"] == 0.96)
    assert np.all(np.diff(b["timestamp"]) == 1.0)  # 1 Hz
    assert len(b) >= 180 and b["altitude"].max() > 10000.0
    others = f[f["icao24"] != TARGET_ICAO24]
    assert others["mass"].isna().all() and others["thrust_setting"].isna().all()
    assert set(b["nacp"]) == {10} and set(b["nacv"]) == {3}  # Σn2, Table III


def test_arrivals_fly_a_3_degree_final(sample) -> None:
    f = sample.frame
    lat, lon = SCHIPHOL_ARP
    e, n, _ = to_enu(f["latitude"], f["longitude"], np.zeros(len(f)), lat, lon)
    d_nm = np.hypot(e - THRESHOLD_27_ENU_M[0], n - THRESHOLD_27_ENU_M[1]) / NM
    by = f.groupby("icao24")["altitude"]
    landed = (by.transform("last") < 200.0) & (by.transform("first") > 1000.0)  # arrivals
    final = landed & f["altitude"].between(500.0, 3500.0)
    assert f["icao24"][landed].nunique() >= 5 and final.sum() > 200
    expected = 50.0 + GLIDE_FT_PER_NM * d_nm[final]
    assert np.abs(f["altitude"][final] - expected).max() < 60.0  # ft: 25-ft steps, position noise


def test_wind_filter_recovers_the_truth_profile(sample) -> None:
    from core.wind.estimate import estimate_wind

    est = estimate_wind(sample)
    k = est.n_steps - 1
    p = est.at_seconds([k])
    t_end = est.t0 + k
    truth = pd.read_csv(TRUTH)
    alts = est.bins.altitude_ft
    err = []
    for j, h in enumerate(alts):
        rows = truth[truth["altitude_ft"] == h].sort_values("timestamp")
        s = np.interp(t_end, rows["timestamp"], rows["wind_speed_ms"])
        d = np.radians(np.interp(t_end, rows["timestamp"], rows["wind_direction_deg"]))
        dense = np.sum(np.abs(est.observations.alt_ft - h) < 500.0) >= 100
        if dense:
            err.append(np.hypot(p.u_ms[0, j] + s * np.sin(d), p.v_ms[0, j] + s * np.cos(d)))
    assert len(err) >= 15
    assert max(err) < 3.0  # m/s, vector error of the final profile


@pytest.mark.montecarlo  # an outcome over seeds: `make test-cpu` reruns it
def test_mass_filter_finds_the_b737_at_60_t(sample) -> None:
    from core.mass.estimate import estimate_mass

    # flown with openap's own physics: the stated thrust-model error of a simulation. One
    # seed's run is a draw (another CPU's exp/log rounding changes which particles survive):
    # measured over seeds 0–19 with numpy's default and its baseline SIMD kernels, single runs
    # are −2.4 to +5.5 % off, η −0.022 to +0.042; the median of three seeds is asked, beyond
    # what any single run of the 40 did
    runs = [estimate_mass(sample, particles=20_000, seed=seed, thrust_error=0.02,
                          segment_choice="longest")  # the climb above 1,500 ft
            for seed in range(3)]
    assert all(e.icao24 == TARGET_ICAO24 and e.truth_mass_kg == 60000.0 for e in runs)
    masses = [e.mass_kg for e in runs]
    assert abs(np.median(masses) - 60000.0) < 0.06 * 60000.0, masses
    assert abs(np.median([e.eta for e in runs]) - 0.96) < 0.05  # effective η = η τ


def test_cli_simulate_scenario_tma_writes_both_files(tmp_path, capsys) -> None:
    """Compressed output too: the truth goes where the app looks for it (one naming rule)."""
    from core.wind import truth_beside
    from viz_app.cli import main

    out = tmp_path / "tma.csv.gz"
    assert main(["simulate", "--scenario", "tma", "--seed", "5", "--out", str(out)]) == 0
    assert "truth wind profile in " + str(tmp_path / "tma_wind_truth.csv") in (
        capsys.readouterr().out)
    flight = load_flight(out)
    assert dict(flight.dropped) == {} and TARGET_ICAO24 in flight.aircraft
    found = truth_beside(flight.path)
    assert found is not None and found.speed_ms.shape == (61, 41)
    truth = pd.read_csv(tmp_path / "tma_wind_truth.csv")
    assert list(truth.columns) == ["timestamp", "altitude_ft", "wind_speed_ms",
                                   "wind_direction_deg"]
    assert len(truth) == 61 * 41 and np.all(np.diff(np.unique(truth["timestamp"])) == 60.0)
    assert main(["simulate", "--scenario", "nope", "--out", str(out)]) == 2


def test_truth_speed_units_consistent_with_reports(sample) -> None:
    """Reported winds scatter around the truth file with about the stated noise (2 m/s)."""
    f = sample.frame
    f = f[f["icao24"] != TARGET_ICAO24]
    from core.scenario_wind import truth_speed_direction

    s, _ = truth_speed_direction(f["timestamp"] - T0, f["altitude"])
    resid = f["wind_speed"].to_numpy() * KT - s
    assert abs(resid.mean()) < 0.2 and 1.6 < resid.std() < 2.6
