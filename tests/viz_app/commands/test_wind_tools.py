"""``viz-app estimate --tune-wind`` and ``viz-app score`` end to end, and their bad input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from core.wind import NOISE_DEFAULTS
from tests.conftest import SAMPLES, SCHIPHOL
from viz_app.cli import main


@pytest.mark.slow
def test_tune_wind_finds_the_sample_noise_and_keeps_it_only_if_it_predicts_better(
        tmp_path, capsys):
    """sample.csv's winds carry white noise of 2 m/s and 5° (core.scenario_tma): R_alt 4 (m/s)²
    and a direction scale of 25/4 deg² per (m/s)². The fit finds them; the settings move only
    when they predict the aircraft left out of the profile better than the defaults."""
    frame = pd.read_csv(SAMPLES / "sample.csv")
    half = tmp_path / "half.csv"  # the first 30 minutes: enough reports, half the time
    frame[frame["timestamp"] < frame["timestamp"].min() + 1800].to_csv(half, index=False)
    out = tmp_path / "tuned.json"
    assert main(["estimate", "--flight", str(half), "--tune-wind", "--particles", "1000",
                 "--json", str(out)]) == 0
    wind = json.loads(out.read_text())["wind"]
    check = wind["tuning"]["held_out"]
    assert 2.0 < check["fitted"]["r_alt"] < 8.0
    assert 6.25 / 2 < check["fitted"]["direction_scale"] < 6.25 * 2
    assert check["fitted"]["bias_var"] < 1.0  # no lasting error in these reports
    better = check["tuned"] < check["given"]
    assert wind["settings"]["tuned"] is better and wind["tuning"]["ok"] is better
    assert (wind["settings"]["r_alt"] == check["fitted"]["r_alt"]) is better
    text = capsys.readouterr().out
    assert "vector RMS on aircraft left out of the profile" in text
    assert ("keeping the given settings" in text) is not better
    r_alt = f"r_alt {check['fitted']['r_alt']:.4g}"  # the fitted values, kept or not
    assert (f"the fit, not applied: {r_alt}" in text) is not better
    assert r_alt in text


def test_tune_wind_with_too_few_reports_keeps_the_defaults(tmp_path, capsys):
    rows = pd.DataFrame({"timestamp": 1.7e9 + pd.Series(range(12)) * 2.0, "icao24": "abc123",
                         "latitude": 52.3, "longitude": 4.76, "altitude": 3000.0,
                         "wind_speed": 20.0, "wind_direction": 270.0})
    path = tmp_path / "few.csv"
    rows.to_csv(path, index=False)
    out = tmp_path / "few.json"
    assert main(["estimate", "--flight", str(path), "--tune-wind", "--json", str(out)]) == 0
    wind = json.loads(out.read_text())["wind"]
    # reported winds: that kind's defaults, said so in the JSON and the summary
    assert wind["settings"]["tuned"] is False
    assert wind["settings"]["r_alt"] == NOISE_DEFAULTS["reported"].r_alt
    assert wind["noise_defaults"]["kind"] == "reported"
    text = capsys.readouterr().out
    assert "too few reports to tune" in text and "defaults for reported" in text


def test_score_prints_a_table_and_writes_json(tmp_path, capsys):
    out = tmp_path / "score.json"
    assert main(["score", "--flight", str(SCHIPHOL), "--splits", "2", "--seed", "3",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    for method in ("filter", "persistence", "bin mean 10 min", "power law"):
        assert method in text
    score = json.loads(out.read_text())["wind_score"]
    assert score["seeds"] == [3, 4] and len(score["splits"]) == 2
    assert score["holdout_share"] == 0.2 and score["settings"]["r_alt"] == 25.0
    assert score["mean_rms"]["filter"]["vector"] < score["mean_rms"]["power law"]["vector"]


@pytest.mark.slow
def test_score_tune_wind_shows_the_untuned_filter_beside(tmp_path, capsys):
    out = tmp_path / "score.json"
    assert main(["score", "--flight", str(SCHIPHOL), "--splits", "2", "--seed", "3",
                 "--tune-wind", "--json", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    score = json.loads(out.read_text())["wind_score"]
    assert score["tuned"] is True and "filter, not tuned" in score["mean_rms"]
    gain = [r["rms"]["filter"]["vector"] - r["rms"]["filter, not tuned"]["vector"]
            for r in score["splits"]]
    line = next(x for x in lines if x.startswith("tuning: "))
    assert line == (f"tuning: {np.mean(gain):+.2f} m/s vector RMS against the settings given, "
                    f"better on {sum(g < 0 for g in gain)} of 2 splits")
    assert any(x.startswith("filter, not tuned ") for x in lines)


@pytest.mark.parametrize(("args", "needle"), [
    (["--holdout-share", "1.5"], "--holdout-share 1.5"),
    (["--splits", "0"], "--splits 0"),
    (["--bias-var", "-1"], "bias_var must be >= 0"),
    (["--bias-tau-s", "0"], "bias_tau_s must be > 0"),
])
def test_score_bad_input_exit_2_one_line(args, needle, capsys):
    assert main(["score", "--flight", str(SCHIPHOL), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and err.startswith("viz-app: error:")


def test_estimate_keeps_a_given_r_alt_and_takes_the_rest_from_the_kind(tmp_path, capsys):
    out = tmp_path / "e.json"
    assert main(["estimate", "--flight", str(SAMPLES / "sample.csv"), "--r-alt", "25",
                 "--json", str(out)]) == 0
    wind = json.loads(out.read_text())["wind"]
    reported = NOISE_DEFAULTS["reported"]
    assert wind["settings"]["r_alt"] == 25.0
    assert (wind["settings"]["alpha"], wind["settings"]["q"]) == (reported.alpha, reported.q)
    assert wind["noise_defaults"]["used_for"] == ["alpha", "q", "direction_scale"]
    line = next(x for x in capsys.readouterr().out.splitlines()
                if x.startswith("wind settings:"))
    assert line.startswith("wind settings: defaults for reported (AMDAR-style) winds: α 0.1 ")
    assert "R_alt 2.25" not in line and line.endswith("; R_alt 25 (m/s)² as given")
