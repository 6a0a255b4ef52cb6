"""``viz-app estimate`` end to end on the bundled samples, and its answers to bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from tests.conftest import ROOT, SAMPLES, SCHIPHOL, in_air_c550, reversed_sample
from viz_app.cli import main


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "viz_app.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_estimate_schiphol_writes_wind_json(tmp_path, capsys):
    out = tmp_path / "est.json"
    assert main(["estimate", "--flight", str(SCHIPHOL), "--json", str(out),
                 "--profile-every", "120"]) == 0
    data = json.loads(out.read_text())
    wind = data["wind"]
    assert set(wind) >= {"altitude_ft", "times", "speed_ms", "speed_var", "direction_deg",
                         "direction_var", "observations_used"}
    assert np.diff(wind["times"])[0] == 120.0
    assert np.asarray(wind["speed_ms"]).shape == (len(wind["times"]), len(wind["altitude_ft"]))
    assert "mass" not in data  # no type codes in this file, and the summary says why
    text = capsys.readouterr().out
    assert "mass: not estimated" in text and "wind:" in text


def test_estimate_decoded_climb_gives_both_keys(tmp_path):
    out = tmp_path / "climb.json"
    assert main(["estimate", "--flight", str(SAMPLES / "climb_BAW3AK_LFBO.csv"),
                 "--aircraft", "a320", "--particles", "5000", "--seed", "1",
                 "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    mass = data["mass"]
    assert mass["icao24"] == "400f99" and mass["typecode"] == "A320" and mass["seed"] == 1
    assert 42_600 <= mass["mass_kg"] <= 78_000  # within [OEW, MTOW] of the A320
    assert len(mass["history"]["t"]) == len(mass["history"]["mass_kg"]) > 30
    assert "wind" in data


def test_estimate_with_the_segment_posterior(tmp_path, capsys, monkeypatch):
    """--segment-posterior adds the posterior without the kernel, the same as the core's on the
    same segment (with the wind profile the command used), from the run prepared once; for the
    whole climb, the core's posterior of the whole climb."""
    from dataclasses import replace

    import core.mass.estimate as estimate
    import viz_app.commands.mass as command
    from core import load_flight
    from core.mass import (
        NOISE_MODELS,
        MassSettings,
        climb_posterior,
        prepare_mass_run,
        segment_posterior,
    )
    from core.wind import WindSettings, estimate_wind

    path = SAMPLES / "climb_BAW3AK_LFBO.csv"
    out = tmp_path / "climb.json"
    prepared = []
    real_prepare = command.prepare_mass_run
    for module in (command, estimate):  # the command's calls and estimate_mass's
        monkeypatch.setattr(module, "prepare_mass_run",
                            lambda *a, **kw: prepared.append(1) or real_prepare(*a, **kw))
    assert main(["estimate", "--flight", str(path), "--aircraft", "a320", "--particles", "2000",
                 "--segment-posterior", "--json", str(out)]) == 0
    assert prepared == [1]  # once, for the filter and the posterior
    monkeypatch.undo()
    post = json.loads(out.read_text())["mass"]["segment_posterior"]
    flight = load_flight(path)
    run = prepare_mass_run(flight, MassSettings(particles=2000), aircraft="a320",
                           wind_profile=estimate_wind(flight, WindSettings()))
    ref = segment_posterior(run.segment.observations, run.params)
    assert post["mass_kg"] == pytest.approx(ref.mass_kg) and post["eta"] == pytest.approx(
        ref.eta_mean)
    assert "segment posterior without the kernel: m = " in capsys.readouterr().out
    # under "evidence" the posterior takes the noise model the evidence chose
    assert main(["estimate", "--flight", str(path), "--aircraft", "a320", "--particles", "2000",
                 "--noise-model", "evidence", "--segment-posterior", "--json", str(out)]) == 0
    mass = json.loads(out.read_text())["mass"]
    chosen = replace(run.params, noise=NOISE_MODELS[mass["noise_model"]])
    ref = segment_posterior(run.segment.observations, chosen)
    assert mass["segment_posterior"]["mass_kg"] == pytest.approx(ref.mass_kg)
    # the whole climb's posterior on the climb's first part (3 s a piece; the whole to FL340
    # took a minute, twice)
    import pandas as pd

    low = tmp_path / "climb_low.csv"
    frame = pd.read_csv(path)
    frame[frame["altitude"] <= 20_000].to_csv(low, index=False)
    assert main(["estimate", "--flight", str(low), "--aircraft", "a320", "--particles", "2000",
                 "--segment-choice", "whole", "--segment-posterior", "--json", str(out)]) == 0
    climb = json.loads(out.read_text())["mass"]["climb_posterior"]
    low_flight = load_flight(low)
    ref = climb_posterior(low_flight, MassSettings(particles=2000), aircraft="a320",
                          wind_profile=estimate_wind(low_flight, WindSettings()))
    assert climb["mass_kg"] == pytest.approx(ref.mass_kg)
    assert len(climb["pieces"]) == len(ref.pieces) >= 2
    # σ_piece weighed by the climb's evidence unless given (the JSON keeps the weights)
    assert climb["piece_thrust_error"] is None
    assert sum(climb["piece_error_weights"].values()) == pytest.approx(1.0, abs=1e-5)
    text = capsys.readouterr().out
    assert "whole climb's posterior without the kernel" in text
    assert "σ_piece from the climb's evidence: likeliest" in text


@pytest.mark.parametrize(("args", "needle"), [
    (["estimate", "--flight", "no/such/file.csv"], "file not found"),
    (["estimate", "--flight", "pyproject.toml"], "pyproject.toml"),
    (["estimate", "--flight", str(SCHIPHOL), "--ground", "95,4"], "out of range"),
    (["estimate", "--flight", str(SCHIPHOL), "--own", "ffffff"], "no such aircraft"),
    (["estimate", "--flight", str(SCHIPHOL), "--bin-ft", "0"], "--bin-ft: 0: out of range"),
    (["estimate", "--flight", str(SAMPLES / "climb_BAW3AK_LFBO.csv"), "--aircraft", "XYZ1"],
     "unknown aircraft type"),
    (["estimate", "--flight", str(SCHIPHOL), "--profile-every", "nan", "--json", "x.json"],
     "--profile-every: nan: not a number"),
    (["estimate", "--flight", str(SCHIPHOL), "--alpha", "-1"], "--alpha: -1: out of range"),
    (["estimate", "--flight", str(SAMPLES / "climb_BAW3AK_LFBO.csv"), "--piece-thrust-error",
      "-1"], "--piece-thrust-error: -1: out of range"),
    (["estimate", "--flight", str(SCHIPHOL), "--nominal", "nan,1000,270"], "--nominal"),
    (["--flight", str(SAMPLES / "sample.csv"), "--port", "70000"], "the port must be 1 to 65,535"),
    (["--flight", "no/such/file.csv"], "file not found"),
    # the type is checked first: before the file is read and any filter compiled
    (["estimate", "--flight", "no/such/file.csv", "--aircraft", "XYZ1"],
     "unknown aircraft type 'XYZ1'"),
    (["estimate", "--flight", "no/such/day/", "--scheduler", "tcp://127.0.0.1:8786"],
     "--flight no/such/day: no such folder of parts"),
    (["estimate", "--flight", str(SAMPLES / "sample.csv"), "--workers", "2"],
     "--scheduler and --workers are for a --flight FOLDER of parts"),
    (["estimate", "--flight", str(SAMPLES / "sample.csv"), "--kernel-sigma", "-5"],
     "--kernel-sigma: -5: out of range"),
])
def test_bad_input_exit_2_one_line_no_traceback(args, needle):
    res = _run(*args)
    assert res.returncode == 2
    err = res.stderr.strip()
    assert "Traceback" not in res.stderr
    assert len(err.splitlines()) == 1 and err.startswith("viz-app: error:") and needle in err


def test_every_option_of_every_command_says_what_it_does(monkeypatch) -> None:
    """Each option of ``viz-app`` and its subcommands has a help text (``--help`` and the
    generated CLI reference show it)."""
    from viz_app import cli

    parsers: list = []

    def grab(self, args=None, namespace=None):
        parsers.append(self)
        raise SystemExit(0)

    monkeypatch.setattr(cli._Parser, "parse_args", grab)
    for name in ["", *cli.COMMANDS]:
        with pytest.raises(SystemExit):
            main([name] if name else [])
    assert len(parsers) == 1 + len(cli.COMMANDS)
    silent = [f"{p.prog} {'/'.join(a.option_strings)}" for p in parsers for a in p._actions
              if a.option_strings and not (a.help or "").strip()]
    assert not silent, f"options without a help text: {silent}"


def test_the_kernel_sigma_reaches_the_filter(tmp_path) -> None:
    """``--kernel-sigma`` sets the paper kernel's σ on the mass (core.limits lists it)."""
    out = tmp_path / "out.json"
    res = _run("estimate", "--flight", str(SAMPLES / "sample.csv"), "--particles", "2000",
               "--kernel", "paper", "--kernel-sigma", "250", "--json", str(out))
    assert res.returncode == 0, res.stderr
    mass = json.loads(out.read_text())["mass"]
    assert (mass["kernel"], mass["kernel_sigma_mass_kg"]) == ("paper", 250)


def test_a_reader_that_stops_reading_gets_no_traceback() -> None:
    """``viz-app estimate … | head -1``: the reader leaves before the summary is written; the
    command ends with 141 (128 + SIGPIPE, what a shell reports) and nothing on stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "viz_app.cli", "estimate", "--flight",
                             str(SAMPLES / "sample.csv"), "--particles", "1000"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # before the command has written anything
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 141, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err


def test_opensky_without_icao24_and_a_broken_truth_file(tmp_path):
    osky = tmp_path / "os.csv"
    osky.write_text("time,lat,lon,baroaltitude\n1,52,4,1000\n")
    res = _run("estimate", "--flight", str(osky))
    assert res.returncode == 2 and "without the column icao24" in res.stderr
    flight = tmp_path / "f.csv"
    flight.write_text((SAMPLES / "sample.csv").read_text())
    (tmp_path / "f_wind_truth.csv").write_text("timestamp,altitude_ft,wind_speed_ms,"
                                                 "wind_direction_deg\n1,0,calm,270\n")
    res = _run("estimate", "--flight", str(flight), "--particles", "100")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "row 2, column 'wind_speed_ms'" in res.stderr


def test_json_write_failure_keeps_nothing_half_written(tmp_path):
    target = tmp_path / "missing_dir" / "out.json"
    res = _run("estimate", "--flight", str(SCHIPHOL), "--json", str(target))
    # refused before the file is read: no work is done for an answer that cannot be written
    assert res.returncode == 2 and f"--json {target}: no folder" in res.stderr
    assert res.stdout == "" and not target.exists()


def test_a_target_not_in_the_file_is_refused_before_the_filters_run():
    res = _run("estimate", "--flight", str(SAMPLES / "sample.csv"), "--target", "abcdef")
    assert res.returncode == 2 and "--target abcdef not in the file" in res.stderr
    assert "wind:" not in res.stdout and "Traceback" not in res.stderr


def test_estimate_says_when_the_segment_does_not_separate_m_and_eta(tmp_path, capsys):
    """The sample's 16-s take-off: a NOTE after the answer and ``separation`` in the JSON; its
    119-s climb separates them: no note."""
    out = tmp_path / "e.json"
    args = ["estimate", "--flight", str(SAMPLES / "sample.csv"), "--particles", "20000"]
    assert main([*args, "--json", str(out)]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("mass:")]
    at = next(i for i, x in enumerate(lines) if x.startswith("mass: m = "))
    assert lines[at + 1].startswith("mass: NOTE the 16-s segment does not separate m and η")
    assert "from the prior" in lines[at + 1]
    sep = json.loads(out.read_text())["mass"]["separation"]
    assert sep["separated"] is False and sep["share_of_mass_range"] > 0.9
    assert main([*args, "--segment-choice", "longest", "--json", str(out)]) == 0
    assert "NOTE" not in capsys.readouterr().out
    assert json.loads(out.read_text())["mass"]["separation"]["separated"] is True


def test_a_separation_check_that_cannot_be_made_leaves_the_answer(tmp_path, capsys, monkeypatch):
    import viz_app.commands.mass as command

    def fails(*_a, **_k):
        raise ValueError("no finite likelihood on this segment")

    monkeypatch.setattr(command, "segment_separation", fails)
    out = tmp_path / "e.json"
    assert main(["estimate", "--flight", str(SAMPLES / "sample.csv"), "--particles", "2000",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "mass: m = " in text and "not judged: no finite likelihood" in text
    assert "separation" not in json.loads(out.read_text())["mass"]


def test_estimate_says_which_estimate_answers(tmp_path, capsys):
    """A climb first seen in the air: the segment posterior answers, the particle filter's answer
    beside it (line and JSON); ``--answer filter`` and the take-off segment: the filter."""
    in_air_c550(tmp_path, 150)
    out = tmp_path / "e.json"
    args = ["estimate", "--flight", str(tmp_path / "air.csv"), "--particles", "5000"]
    assert main([*args, "--json", str(out)]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("mass:")]
    answer = next(x for x in lines if x.startswith("mass: m = "))
    assert "from the segment posterior (no take-off segment" in answer
    beside = next(x for x in lines if x.startswith("mass: particle filter beside it: m = "))
    mass = json.loads(out.read_text())["mass"]
    assert mass["answered_by"] == "segment posterior"
    assert f"{mass['mass_kg']:,.0f}" in answer
    assert f"{mass['particle_filter']['mass_kg']:,.0f}" in beside
    assert mass["mass_kg"] != mass["particle_filter"]["mass_kg"]
    assert main([*args, "--answer", "filter", "--json", str(out)]) == 0
    assert "beside it" not in capsys.readouterr().out
    mass = json.loads(out.read_text())["mass"]
    assert mass["answered_by"] == "particle filter" and "particle_filter" not in mass
    assert main(["estimate", "--flight", str(SAMPLES / "sample.csv"), "--particles", "5000",
                 "--json", str(out)]) == 0  # the take-off segment
    assert json.loads(out.read_text())["mass"]["answered_by"] == "particle filter"


@pytest.mark.parametrize("seconds, fails_in, why, stands, absent", [
    (150, "segment_posterior", "the segment's likelihood is not finite at any (m, η)",
     "the segment posterior cannot answer ({why}): the particle filter's answer stands", ()),
    (370, "climb_posterior", "the climb's likelihood lies outside the prior of eq. 27 everywhere",
     "the whole climb's posterior cannot answer ({why}): the segment posterior's answer "
     "stands", ("climb_posterior",)),
])
def test_an_estimate_that_cannot_answer_leaves_the_one_before(tmp_path, capsys, monkeypatch,
                                                              seconds, fails_in, why, stands,
                                                              absent):
    """On a climb first seen in the air, the segment posterior (150 s) or the whole climb's
    posterior (370 s, three pieces) fails: one line says so, the answer before it (the
    filter's, the segment posterior's) stands and the command ends well."""
    path = in_air_c550(tmp_path, seconds)

    def fails(*_args, **_kw):
        raise ValueError(why)

    monkeypatch.setattr(f"viz_app.commands.mass.{fails_in}", fails)
    out = tmp_path / "e.json"
    assert main(["estimate", "--flight", str(path), "--particles", "2000",
                 "--json", str(out)]) == 0
    assert "mass: " + stands.format(why=why) in capsys.readouterr().out
    mass = json.loads(out.read_text())["mass"]
    assert mass["answered_by"] == ("particle filter" if fails_in == "segment_posterior"
                                   else "segment posterior")
    assert not set(absent) & set(mass)


def test_a_climb_seen_in_the_air_is_answered_by_its_whole_climb(tmp_path, capsys):
    """A 370-s climb first seen in the air, flown with openap's engine (its three pieces agree):
    the whole climb's posterior answers, at its first report, the segment posterior and the
    filter beside it (lines and JSON). ``--answer posterior`` keeps the segment posterior and
    says how to combine the pieces; a 150-s climb (one piece) and the take-off segment get
    neither."""
    def run(path, *extra: str) -> tuple[list[str], dict]:
        out = tmp_path / "e.json"
        assert main(["estimate", "--flight", str(path), "--particles", "2000", "--json",
                     str(out), *extra]) == 0
        lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("mass:")]
        return lines, json.loads(out.read_text())["mass"]

    hint = ("mass: the climb has 3 pieces of up to 120 s; --segment-choice whole "
            "--segment-posterior crosses their m–η ridges for one take-off mass")
    in_air_c550(tmp_path, 370, fuel_burn=True)
    lines, mass = run(tmp_path / "air.csv")
    climb = mass["climb_posterior"]
    assert mass["answered_by"] == "whole climb posterior" and len(climb["pieces"]) == 3
    assert mass["mass_kg"] == climb["mass_kg"] and mass["mass_at_unix_s"] == climb["t_ref"]
    assert climb["truth_mass_kg"] == pytest.approx(6300.0, rel=1e-3)  # at the first report
    assert f"mass: truth in file {climb['truth_mass_kg']:,.0f} kg" in "\n".join(lines)
    assert abs(mass["mass_kg"] - 6300.0) <= 2.0 * mass["mass_std_kg"]
    assert mass["particle_filter"]["mass_kg"] != mass["mass_kg"] != \
        mass["segment_posterior"]["mass_kg"]
    answer = next(x for x in lines if x.startswith("mass: m = "))
    assert f"{mass['mass_kg']:,.0f} ± {mass['mass_std_kg']:,.0f} kg at " in answer
    assert "from the whole climb posterior (no take-off segment, the climb's 3 pieces agree: " \
        "p(σ_piece ≤ 0.01) " in answer
    assert any(x.startswith("mass: particle filter beside it: m = ") for x in lines)
    assert any(x.startswith("mass: segment posterior without the kernel: m = ") for x in lines)
    assert not any("NOTE" in x for x in lines)  # the one segment's ridge is not the answer's
    assert hint not in lines
    lines, mass = run(tmp_path / "air.csv", "--answer", "posterior")
    assert mass["answered_by"] == "segment posterior" and "climb_posterior" not in mass
    assert hint in lines and "mass_at_unix_s" not in mass
    in_air_c550(tmp_path, 150)
    lines, mass = run(tmp_path / "air.csv")
    assert mass["answered_by"] == "segment posterior"
    assert not any("--segment-choice whole" in x for x in lines)
    lines, mass = run(SAMPLES / "sample.csv")  # the take-off segment
    assert mass["answered_by"] == "particle filter" and "climb_posterior" not in mass
    assert not any("--segment-choice whole" in x for x in lines)


@pytest.mark.slow
@pytest.mark.montecarlo
def test_estimate_warns_when_the_model_does_not_fit_the_data(tmp_path, capsys):
    """The sample with every altitude of the file reversed in time (climbs flown as descents
    under the same positions and speeds): no seed's answer is called converged or left without
    a WARNING, and a misfit names the observable farthest outside; the sample itself gets
    none."""
    bad = reversed_sample(tmp_path)
    out = tmp_path / "e.json"
    for seed in ("0", "1", "2"):
        assert main(["estimate", "--flight", str(bad), "--particles", "20000", "--seed", seed,
                     "--json", str(out)]) == 0
        lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("mass:")]
        warnings = [x for x in lines if x.startswith("mass: WARNING")]
        assert len(warnings) == 1 and not any("converged after" in x for x in lines), lines
        mass = json.loads(out.read_text())["mass"]
        assert mass["converged_after_s"] is None
        if "does not fit" in warnings[0]:
            assert mass["misfit"]["misfit"] is True and mass["misfit"]["inside_95"] < 0.85
            assert "inside: altitude" in warnings[0] and "more particles" in warnings[0]
            assert "NOTE" not in "\n".join(lines)  # no claim on m and η's separation
        else:
            assert mass["collapse"]["collapsed"] is True
    assert main(["estimate", "--flight", str(bad), "--particles", "20000", "--segment-choice",
                 "whole", "--json", str(out)]) == 0  # each piece's warning, and the first's
    text = capsys.readouterr().out
    pieces = json.loads(out.read_text())["mass"]["pieces"]
    flagged = sum(p["misfit"] or p["collapsed"] for p in pieces)
    assert flagged and f"mass: WARNING in {flagged} of {len(pieces)} pieces, e.g. piece" in text
    assert main(["estimate", "--flight", str(SAMPLES / "sample.csv"), "--particles", "20000",
                 "--json", str(out)]) == 0
    assert "WARNING" not in capsys.readouterr().out
    assert json.loads(out.read_text())["mass"]["misfit"]["misfit"] is False


def test_the_command_says_why_its_first_run_is_long(capsys) -> None:
    """A compile during the command's work is named on stderr, with its time; a run that
    compiles nothing says nothing of it."""
    import numba

    from viz_app.cli import saying_compiles

    @numba.njit
    def twice(x):
        return 2 * x

    with saying_compiles():
        assert twice(2) == 4
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("viz-app: compiling the filters for this machine")
    assert err[1].startswith("viz-app: compiled in ") and len(err) == 2
    with saying_compiles():
        assert twice(3) == 6
    assert capsys.readouterr().err == ""
