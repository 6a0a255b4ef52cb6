"""The wind truth beside a simulated flight, and the estimate against it."""

from __future__ import annotations

import numpy as np
import pytest

from core.errors import FlightDataError
from core.flight import load_flight
from core.wind.estimate import estimate_wind
from core.wind.truth import truth_beside
from tests.conftest import SAMPLES, SCHIPHOL


def test_sample_has_truth_and_the_estimate_is_close():
    truth = truth_beside(SAMPLES / "sample.csv")
    assert truth is not None and truth.speed_ms.shape == (len(truth.t), len(truth.alt_ft))
    est = estimate_wind(load_flight(SAMPLES / "sample.csv"))
    k = est.n_steps - 1
    p = est.at_seconds([k])
    err = truth.vector_error(est.t0 + k, est.bins.altitude_ft, p.u_ms[0], p.v_ms[0])
    dense = np.bincount(est.bins.weights(est.observations.alt_ft)[0],
                        minlength=est.bins.n) >= 100
    assert dense.sum() >= 5
    assert np.median(err[dense]) < 2.5  # m/s, reports carry 2 m/s of noise


def test_no_truth_beside_real_data():
    assert truth_beside(SCHIPHOL) is None


def test_bad_truth_file_is_named(tmp_path):
    (tmp_path / "f.csv").write_text("x\n")
    (tmp_path / "f_wind_truth.csv").write_text("timestamp,altitude_ft\n1,0\n")
    with pytest.raises(FlightDataError, match=r"f_wind_truth\.csv: wind truth without column"):
        truth_beside(tmp_path / "f.csv")


def test_one_naming_rule_for_the_truth_file(tmp_path) -> None:
    from core.wind import truth_path

    for name in ("f.csv", "f.csv.gz", "f.jsonl", "f.jsonl.gz"):
        assert truth_path(tmp_path / name) == tmp_path / "f_wind_truth.csv"
    assert truth_path("a.b/x.y.csv").name == "x.y_wind_truth.csv"
