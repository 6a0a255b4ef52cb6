"""The Learn tab: stage texts carry the paper's example numbers, read from real snapshots."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from core.mass.filter import FilterParams
from core.mass.noise import noise_model
from core.units import NM
from core.wind.estimate import WindEstimate, WindSettings
from core.wind.kalman import WindFilterRun
from core.wind.observations import WindObservations
from core.wind.own_track import OwnTrack
from tests.viz_app.mass_fakes import fake_mass_snapshot
from viz_app.tabs.learn.lessons import (
    MASS_STAGES,
    WIND_STAGES,
    Question,
    mass_lesson,
    mass_questions,
    wind_lesson,
    wind_questions,
)
from viz_app.tabs.learn.lessons.mathml import NS, fmt
from viz_app.tabs.learn.lessons.wind import ONE_BIN, TWO_BINS

FIRST = (ONE_BIN, TWO_BINS)

MATH = re.compile(r"<math\b.*?</math>", re.S)
T0 = 1_500_000_000.0


def one_report_estimate(alt_ft: float = 1700.0, d_nm: float = 3.2, speed_ms: float = 12.0,
                        t_s: tuple[float, ...] = (0.4, 5.2)) -> WindEstimate:
    """A real WindEstimate from reports at ``alt_ft``, ``d_nm`` east of a ground station."""
    n = len(t_s)
    t = T0 + np.asarray(t_s)
    obs = WindObservations(
        t=t, icao24=np.array(["abc123"] * n, dtype=object), alt_ft=np.full(n, alt_ft),
        east_m=np.full(n, d_nm * NM), north_m=np.zeros(n), speed_ms=np.full(n, speed_ms),
        direction_deg=np.full(n, 270.0), u_ms=np.full(n, speed_ms), v_ms=np.zeros(n),
        derived=np.zeros(n, dtype=bool))
    settings = WindSettings(r_alt=6.25, alpha=0.5, q=0.01, p0=100.0)
    own = OwnTrack("ground", "ground station test", np.zeros(1), np.zeros(1))
    d = own.distance_nm(obs.east_m, obs.north_m)
    bins = settings.bins
    x0 = np.full(bins.n, 10.0)
    runs = {
        "speed": WindFilterRun(bins, settings.speed_params, t, obs.alt_ft, obs.speed_ms, d, x0,
                               T0),
        "direction": WindFilterRun(bins, settings.direction_params, t, obs.alt_ft,
                                   obs.direction_deg, d, np.full(bins.n, 270.0), T0),
    }
    return WindEstimate(settings, own, obs, d, runs)


def maths(md: str) -> list[ET.Element]:
    """Every <math> element of a lesson, parsed as XML (raises if one is malformed)."""
    found = MATH.findall(md)
    return [ET.fromstring(m) for m in found]


@pytest.fixture(scope="module")
def est() -> WindEstimate:
    return one_report_estimate()


def test_the_1700_ft_example_shows_c_and_r(est: WindEstimate) -> None:
    snap = est.runs["speed"].snapshot(0)
    c_text = wind_lesson(snap, est, "building C")
    # eq. 7 of the paper: 0.6 on 1500 ft, 0.4 on 2000 ft
    assert "observation at 1700 ft: C = [0.6, 0.4] on 1500/2000 ft" in c_text
    r_text = wind_lesson(snap, est, "R from d")
    r_expected = 6.25 + 0.5 * 3.2  # eq. 10-11 by hand: R_alt + α·d
    assert "d = 3.2 NM" in r_text
    assert f"R = 6.25 + 0.5·3.2 = {r_expected:g}" in r_text
    assert float(snap.R[0]) == pytest.approx(r_expected)


def test_direction_lesson_uses_the_direction_filters_r(est: WindEstimate) -> None:
    snap = est.runs["direction"].snapshot(0)
    text = wind_lesson(snap, est, "R from d", quantity="direction")
    r = 36 * 6.25 + 36 * 0.5 * 3.2  # DIRECTION_SCALE (deg per m/s)² times the speed filter's
    assert f"= {r:g} deg²" in text


@pytest.mark.parametrize("stage", WIND_STAGES)
def test_every_wind_stage_renders_with_and_without_observations(est: WindEstimate,
                                                                stage: str) -> None:
    run = est.runs["speed"]
    with_obs, without = run.snapshot(0), run.snapshot(2)
    assert len(with_obs.y) == 1 and len(without.y) == 0
    for snap in (with_obs, without):
        md = wind_lesson(snap, est, stage)
        assert md.startswith(f"### {stage}")
        # the one- and two-bin lessons use the learner's numbers, not the flight's
        assert ("#### Your numbers" if stage in FIRST else "#### This step") in md
        elements = maths(md)
        assert elements, "each stage shows at least one equation"
        assert all(e.tag == f"{{{NS}}}math" for e in elements)
    no_obs = wind_lesson(without, est, stage)
    if stage not in ("power-law start", *FIRST):
        assert "only P grows by Q" in no_obs


def test_p_plus_q_reads_the_prior_covariance(est: WindEstimate) -> None:
    run = est.runs["speed"]
    snap = run.snapshot(5)  # second report, 5 s after the first
    p_1500 = float(snap.P_prior[3, 3])  # bin 3 = 1500 ft
    assert p_1500 == pytest.approx(run.snapshot(0).P[3, 3] + 5 * 0.01)  # eq. 12, five seconds
    text = wind_lesson(snap, est, "P + Q")
    assert f"| 1500 | {fmt(p_1500)} (m/s)²" in text
    assert "q = 0.01 (m/s)² per second" in text


def test_update_stage_shows_the_innovation(est: WindEstimate) -> None:
    snap = est.runs["speed"].snapshot(0)
    text = wind_lesson(snap, est, "update")
    e = float(snap.e[0])
    assert e == pytest.approx(12.0 - 10.0)  # y − C x0 with x0 = 10 everywhere (eq. 9)
    assert "e = 2 m/s" in text


def test_missing_estimate_degrades_to_a_note() -> None:
    md = wind_lesson(None, None, "S and K")
    assert "not available" in md
    maths(md)
    with pytest.raises(ValueError, match="unknown stage"):
        wind_lesson(None, None, "gain")


class _Perf:  # the fields the lesson reads; performance("B737") would need openap's tables
    typecode, name, oew_kg, mtow_kg = "B737", "Boeing 737-700", 37_600.0, 70_000.0
    wing_area_m2, cd0, k, engine = 124.6, 0.022, 0.043, "CFM56-7B26"


@pytest.mark.parametrize("stage", MASS_STAGES)
def test_every_mass_stage_renders(stage: str) -> None:
    rng = np.random.default_rng(3)
    params = FilterParams(perf=_Perf(), noise=noise_model("n2"), particles=2000)  # type: ignore
    for initial in (True, False):
        snap = fake_mass_snapshot(initial, rng)
        for p in (params, None):
            md = mass_lesson(snap, stage, p)
            assert md.startswith(f"### {stage}")
            maths(md)
            assert "m = 55,000 ± 4,000 kg" in md
    assert "not available" in mass_lesson(None, stage)


def test_mass_numbers_come_from_the_snapshot() -> None:
    rng = np.random.default_rng(4)
    params = FilterParams(perf=_Perf(), noise=noise_model("n2"), particles=2000)  # type: ignore
    snap = fake_mass_snapshot(False, rng)
    weight = mass_lesson(snap, "weight", params)
    assert "812.5" in weight and "40.6 %" in weight  # ESS / N = 812.5 / 2000
    assert "<mtext>\u00a0of N = 2,000\u00a0</mtext>" in weight  # spaces MathML keeps
    assert "not observed" in weight  # the NaN wind of this step
    resample = mass_lesson(snap, "resample", params)
    assert f"{np.unique(snap.ancestors).size:,} distinct" in resample
    kernel = mass_lesson(snap, "kernel", params)
    assert "129.6" in kernel  # eq. 40: 0.004·(70000 − 37600)
    first = mass_lesson(fake_mass_snapshot(True, rng), "weight", params)
    assert "not weighed" in first


@pytest.mark.parametrize("questions", [wind_questions(), mass_questions()])
def test_questions_are_well_formed(questions: list[Question]) -> None:
    assert len(questions) >= 3
    for q in questions:
        assert 0 <= q.answer < len(q.choices) and len(set(q.choices)) == len(q.choices)
        assert q.reveal(q.answer).startswith("Right")
        wrong = (q.answer + 1) % len(q.choices)
        assert q.reveal(wrong).startswith("Not quite")


def test_question_answers_follow_the_filters() -> None:
    """The wind answers checked against the core: C for 1000 ft bins, K against α."""
    from core.wind.bins import AltitudeBins

    c = AltitudeBins(1000.0, 10000.0).c_matrix([1700.0])[0]
    q = wind_questions()[2]
    assert q.choices[q.answer] == f"[{c[1]:.1f}, {c[2]:.1f}] on 1000/2000 ft"
    far = one_report_estimate(d_nm=20.0)
    gain = far.runs["speed"].snapshot(0).K[:, 0].max()
    s2 = WindSettings(r_alt=6.25, alpha=1.0)
    run2 = WindFilterRun(s2.bins, s2.speed_params, far.observations.t, far.observations.alt_ft,
                         far.observations.speed_ms, far.d_nm, np.full(s2.bins.n, 10.0), T0)
    q = wind_questions()[0]
    assert (run2.snapshot(0).K[:, 0].max() < gain) == (q.choices[q.answer] == "K shrinks")
