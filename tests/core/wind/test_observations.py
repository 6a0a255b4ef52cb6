"""Wind observations: ground − air vector (paper Fig. 1) and the quality control of section III."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from core.flight import load_flight
from core.units import KT
from core.wind.observations import (
    speed_direction_from_uv,
    uv_from_speed_direction,
    wind_observations,
)

HEADER = "timestamp,icao24,latitude,longitude,altitude,groundspeed,track,tas,heading\n"


def _flight(tmp_path, rows):
    p = tmp_path / "w.csv"
    p.write_text(HEADER + "".join(rows))
    return load_flight(p)


def test_ground_minus_air_vector(tmp_path):
    # Heading north at 100 kt TAS, tracking north at 80 kt over ground: a 20 kt wind FROM north.
    # Heading north, tracking 010° at 100 kt: the wind (17.4, -1.5) kt blows toward 095°,
    # i.e. comes from 275° (half the 10° drift angle off the beam, isosceles triangle).
    f = _flight(tmp_path, ["1,abcdef,52,4,3000,80,0,100,0\n",
                           "2,abcdef,52,4,3000,100,10,100,0\n"])
    obs = wind_observations(f)
    assert obs.speed_ms[0] == pytest.approx(20 * KT)
    assert obs.direction_deg[0] == pytest.approx(0.0, abs=1e-9)
    gx, gy = 100 * np.sin(np.radians(10)), 100 * np.cos(np.radians(10))
    assert obs.u_ms[1] == pytest.approx(gx * KT) and obs.v_ms[1] == pytest.approx((gy - 100) * KT)
    assert obs.direction_deg[1] == pytest.approx(275.0)
    assert obs.derived.all()


def test_reported_wind_columns_take_precedence(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("timestamp,icao24,latitude,longitude,altitude,wind_speed,wind_direction\n"
                 "1,abcdef,52,4,3000,20,270\n")
    obs = wind_observations(load_flight(p))
    assert obs.speed_ms[0] == pytest.approx(20 * KT)
    assert obs.direction_deg[0] == pytest.approx(270.0)
    assert obs.u_ms[0] == pytest.approx(20 * KT)  # from the west: blows toward the east
    assert not obs.derived[0]


def test_gross_errors_outliers_and_ground_rows_rejected_and_counted(tmp_path):
    rows = [f"{t},abcdef,52,4,3000,{200 + (t % 3)},90,{190 + (t % 2)},90\n" for t in range(20)]
    rows[10] = "10,abcdef,52,4,3000,200,90,150,270\n"  # 350 kt tailwind-ish: gross error
    rows[15] = "15,abcdef,52,4,3000,240,90,190,90\n"  # 50 kt off its neighbours: outlier
    rows.append("30,abcdef,52,4,0,20,90,30,90\n")  # taxiing: no air-vector wind
    obs = wind_observations(_flight(tmp_path, rows))
    assert len(obs) == 18
    assert obs.rejected == {
        "too slow for an air-vector wind (on the ground?)": 1,
        "gross error (wind > 100 m/s)": 1,
        "outlier (> 10 m/s from its aircraft's running median)": 1,
    }
    assert 10.0 not in obs.t and 15.0 not in obs.t


def test_shared_schiphol_hour_gross_errors_removed(schiphol_flight):
    obs = wind_observations(schiphol_flight)
    assert len(obs) > 30_000
    assert obs.speed_ms.max() < 100.0
    assert sum(obs.rejected.values()) > 0


@pytest.mark.parametrize("direction", [0.0, 45.0, 90.0, 179.0, 270.0, 359.0])
def test_uv_round_trip(direction):
    u, v = uv_from_speed_direction(np.array([12.0]), np.array([direction]))
    s, d = speed_direction_from_uv(u, v)
    assert s[0] == pytest.approx(12.0) and d[0] == pytest.approx(direction)


def test_rows_without_wind_data_are_not_observations(tmp_path):
    p = tmp_path / "n.csv"
    pd.DataFrame({"timestamp": [1, 2], "icao24": ["abcdef"] * 2, "latitude": [52, 52],
                  "longitude": [4, 4], "altitude": [1000, 1100]}).to_csv(p, index=False)
    assert len(wind_observations(load_flight(p))) == 0
