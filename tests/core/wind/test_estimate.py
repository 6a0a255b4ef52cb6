"""Both wind filters over a flight file: settings, own track, JSON, robustness to messy input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from core.flight import load_flight
from core.wind.estimate import WindSettings, estimate_wind
from core.wind.own_track import airborne, ground_station


def test_schiphol_json_shape(schiphol_flight):
    est = estimate_wind(schiphol_flight)
    j = est.to_json(60.0)
    n_rows = len(j["times"])
    assert j["altitude_ft"] == [500.0 * i for i in range(21)]
    assert n_rows == 61  # 0, 60, ..., 3540 s and the last second 3599
    assert j["times"][1] - j["times"][0] == 60.0
    for key in ("speed_ms", "speed_var", "direction_deg", "direction_var"):
        assert np.asarray(j[key]).shape == (n_rows, 21)
    assert np.all(np.asarray(j["speed_var"]) > 0)
    assert np.all((np.asarray(j["direction_deg"]) >= 0) & (np.asarray(j["direction_deg"]) < 360))
    assert j["observations_used"] == len(est.observations) > 5000
    # More data, less uncertainty: the mean variance at the end is below the start's.
    assert np.mean(j["speed_var"][-1]) < np.mean(j["speed_var"][0])


def test_shuffled_duplicated_file_gives_same_estimate(tmp_path, schiphol_flight):
    src = schiphol_flight.frame
    sub = src[src["timestamp"] < src["timestamp"].min() + 600][
        ["timestamp", "icao24", "latitude", "longitude", "altitude", "groundspeed", "track",
         "tas", "heading"]]
    clean = tmp_path / "clean.csv"
    sub.to_csv(clean, index=False)
    messy = tmp_path / "messy.csv"
    pd.concat([sub, sub.iloc[::7]]).sample(frac=1.0, random_state=5).to_csv(messy, index=False)
    a = estimate_wind(load_flight(clean)).to_json(30)
    b = estimate_wind(load_flight(messy)).to_json(30)
    assert a == b


def test_alpha_weights_distant_reports_less(schiphol_flight):
    """R = R_alt + α d (eq. 10): with a larger α the far reports pull the estimate less."""
    own = ground_station(schiphol_flight)
    near = estimate_wind(schiphol_flight, WindSettings(alpha=0.0), own)
    far = estimate_wind(schiphol_flight, WindSettings(alpha=5.0), own)
    gain_near = np.abs(near.runs["speed"].snapshot(1800).K).sum()
    gain_far = np.abs(far.runs["speed"].snapshot(1800).K).sum()
    if near.runs["speed"].snapshot(1800).obs.size:
        assert gain_far < gain_near
    assert not np.allclose(near.at_seconds([3599]).speed_ms, far.at_seconds([3599]).speed_ms)


def test_airborne_mode_distance_is_to_the_track(schiphol_flight):
    icao = schiphol_flight.frame.groupby("icao24").size().idxmax()
    own = airborne(schiphol_flight, icao)
    est = estimate_wind(schiphol_flight, WindSettings(), own)
    tr = schiphol_flight.track(icao)
    d_own = own.distance_nm(tr["east_m"].to_numpy(), tr["north_m"].to_numpy())
    assert np.max(d_own) < 0.5  # its own positions lie on its track (thinned)
    assert est.own.kind == "airborne" and len(est.observations) > 0


def test_components_variant_runs_and_agrees_roughly(schiphol_flight):
    a = estimate_wind(schiphol_flight, WindSettings()).at_seconds([3599])
    b = estimate_wind(schiphol_flight, WindSettings(variant="components")).at_seconds([3599])
    mid = slice(2, 18)  # bins with plenty of data
    assert np.median(np.abs(a.speed_ms[0, mid] - b.speed_ms[0, mid])) < 3.0
    diff = (a.direction_deg[0, mid] - b.direction_deg[0, mid] + 180) % 360 - 180
    assert np.median(np.abs(diff)) < 10.0


def test_vector_at_interpolates_the_profile(schiphol_flight):
    est = estimate_wind(schiphol_flight)
    k = 2000
    prof = est.at_seconds([k])
    u, _v, uvar, vvar = est.vector_at(np.array([est.t0 + k + 0.5] * 2), np.array([1500.0, 1750.0]))
    assert u[0] == pytest.approx(prof.u_ms[0, 3])
    assert u[1] == pytest.approx(0.5 * (prof.u_ms[0, 3] + prof.u_ms[0, 4]))
    assert np.all(uvar > 0) and np.all(vvar > 0)


def test_no_wind_data_is_a_clear_error(tmp_path):
    p = tmp_path / "plain.csv"
    p.write_text("timestamp,icao24,latitude,longitude,altitude\n1,abcdef,52,4,1000\n")
    with pytest.raises(ValueError, match="no wind or air-vector columns"):
        estimate_wind(load_flight(p))


def test_profile_along_the_own_path_is_persistence_of_now(schiphol_flight):
    """III.B: later points of the planned path get today's profile at their altitude."""
    icao = schiphol_flight.frame.groupby("icao24").size().idxmax()
    est = estimate_wind(schiphol_flight, WindSettings(), airborne(schiphol_flight, icao))
    t_now = est.t0 + 1200
    path = est.along_own_track(t_now)
    assert np.all(path["t"] >= t_now) and len(path["t"]) > 0
    now = est.at_seconds([1200])
    expected = est.bins.interpolate(now.speed_ms[0], path["alt_ft"])
    np.testing.assert_allclose(path["speed_ms"], expected)
    # the same altitudes later in the hour would see a different (updated) profile
    later = est.along_path(t_now + 1800, path["alt_ft"])
    assert not np.allclose(later["speed_ms"], path["speed_ms"])
    assert np.all((path["direction_deg"] >= 0) & (path["direction_deg"] < 360))
    with pytest.raises(ValueError, match="no planned path"):
        estimate_wind(schiphol_flight).along_own_track(t_now)


def test_given_distances_give_the_same_estimate(schiphol_flight):
    """A rerun may pass the observations and their distances: the estimate is unchanged."""
    from core.wind.observations import wind_observations

    icao = schiphol_flight.frame.groupby("icao24").size().idxmax()
    own = airborne(schiphol_flight, icao)
    obs = wind_observations(schiphol_flight)
    d = own.distance_nm(obs.east_m, obs.north_m)
    settings = WindSettings(alpha=1.5)
    a = estimate_wind(schiphol_flight, settings, own).to_json(120)
    b = estimate_wind(schiphol_flight, settings, own, observations=obs, d_nm=d).to_json(120)
    assert a == b


@pytest.mark.parametrize("variant, names", [("speed_direction", ("speed", "direction")),
                                            ("components", ("east", "north"))])
def test_json_has_settings_and_consistency(schiphol_flight, variant, names):
    settings = WindSettings(variant=variant, r_alt=9.0, q=0.002)
    j = estimate_wind(schiphol_flight, settings).to_json(600.0)
    s = j["settings"]
    for key in ("alpha", "q", "r_alt", "bin_ft", "top_ft", "max_distance_nm", "variant",
                "bias_var", "bias_tau_s", "direction_scale", "p0"):
        assert key in s
    assert (s["r_alt"], s["q"], s["variant"]) == (9.0, 0.002, variant)
    assert s.pop("tuned") is False
    assert WindSettings(**{**s, "nominal": None}) == settings  # every value, nothing else
    assert set(j["consistency"]) == set(names)
    for c in j["consistency"].values():
        assert c["nis_mean"] > 0 and 0 < c["nis_inside_95"] <= 1 and c["log_likelihood"] < 0
        assert c["seconds"] > 2000
