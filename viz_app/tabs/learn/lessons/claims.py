"""The measures a question file can name: each runs the core with the question's control at its
values (over the current default settings) and says what happened, in the words of the
question's ``effects`` (``rises``/``falls``/``same`` or an outcome). The tests run every
question's measure and assert the effect its answer claims; an instructor's new question
reuses one of these by name.

Wind measures run the Kalman filter of in 't Veld on a few synthetic reports at a ground
station (the one- and two-bin measures: the first lessons' filter,
:mod:`viz_app.tabs.learn.lessons.first_steps`, the question's control a field of its numbers); mass
measures run the particle filter of Sun et al. on a simulated 120 s B737 climb (60 t, η 0.96)
with 2,000 particles unless the question sets ``particles``. A particle filter's run is a draw
(which particles survive a resampling changes with the last bit of exp/log on another CPU), so a
mass measure is taken over several seeds (the median over ``MASS_SEEDS``; ``against_seeds``
over ``SPREAD_SEEDS``), never from one seed's run.
"""

from __future__ import annotations

import dataclasses
import functools
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from core import load_flight
from core.mass import (
    FilterParams,
    MassSettings,
    climb_segment,
    noise_model,
    performance,
    run_mass_filter,
    simulate_climb,
)
from core.wind import WindFilterRun, WindSettings
from viz_app.tabs.learn.lessons.first_steps import LessonNumbers, scalar_steps, two_bin_snapshots
from viz_app.tabs.learn.lessons.question_files import Question

MASS_PARTICLES = 2000
MASS_SEEDS = (0, 1, 2, 3, 4)  # a mass measure's median over these runs
SPREAD_SEEDS = tuple(range(8))  # against_seeds: paired runs of both values
T0 = 1_700_000_000.0


def trend(before: float, after: float, rtol: float = 1e-3) -> str:
    """``rises``, ``falls`` or ``same`` (within ``rtol`` of the larger magnitude)."""
    if abs(after - before) <= rtol * max(abs(before), abs(after), 1e-12):
        return "same"
    return "rises" if after > before else "falls"


def _number(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


# --- wind -------------------------------------------------------------------------------------


def _wind(control: str, value: str) -> WindSettings:
    changes: dict[str, Any] = {control: _number(value)}
    return dataclasses.replace(WindSettings(), **changes)


def _run(s: WindSettings, t_s: list[float], alt_ft: float, d_nm: float,
         speed_ms: float = 12.0) -> WindFilterRun:
    n = len(t_s)
    bins = s.bins
    return WindFilterRun(bins, s.speed_params, T0 + np.asarray(t_s, dtype=float),
                         np.full(n, alt_ft), np.full(n, speed_ms), np.full(n, d_nm),
                         np.full(bins.n, 8.0), T0)


def gain_far(q: Question) -> str:
    """Largest K of one report 20 NM from the own track at 2,400 ft."""
    k = [_run(_wind(q.control, v), [0.0], 2400.0, 20.0).snapshot(0).K[:, 0].max()
         for v in q.values]
    return trend(*k)


def sigma_growth(q: Question) -> str:
    """√P of the report's bin after 60 s without reports, minus right after the report."""
    out = []
    for v in q.values:
        run = _run(_wind(q.control, v), [0.0], 2400.0, 0.0)
        j = int(np.argmax(run.snapshot(0).C[0]))
        out.append(float(np.sqrt(run.snapshot(60).P[j, j]) - np.sqrt(run.snapshot(0).P[j, j])))
    return trend(*out)


def c_of_report(q: Question) -> str:
    """C's two weights of a report at ``report_alt_ft`` and their bins."""
    s = _wind(q.control, q.values[0])
    alt = float(q.extra.get("report_alt_ft", "1700"))
    c = s.bins.c_matrix([alt])[0]
    nz = np.flatnonzero(c)
    a = s.bins.altitude_ft
    return f"[{c[nz[0]]:.1f}, {c[nz[-1]]:.1f}] on {a[nz[0]]:.0f}/{a[nz[-1]]:.0f} ft"


def step_towards_report(q: Question) -> str:
    """|x − x_prior| at the report's bin, for a report on the own track 4 m/s off the prior."""
    out = []
    for v in q.values:
        snap = _run(_wind(q.control, v), [0.0], 2000.0, 0.0, speed_ms=12.0).snapshot(0)
        j = int(np.argmax(snap.C[0]))
        out.append(abs(float(snap.x[j] - snap.x_prior[j])))
    return trend(*out)


def without_reports(q: Question) -> str:
    """``same`` when x stays and P grows over 60 s without reports, else ``changes``."""
    run = _run(_wind(q.control, q.values[0]), [0.0], 2400.0, 0.0)
    a, b = run.snapshot(0), run.snapshot(60)
    stays = np.allclose(a.x, b.x) and bool(np.all(np.diag(b.P) > np.diag(a.P)))
    return "same" if stays else "changes"


# --- one and two bins (the first wind lessons) ------------------------------------------------


def _numbers(q: Question, value: str) -> LessonNumbers:
    return dataclasses.replace(LessonNumbers(), **{q.control: float(value)})


def one_bin_first_gain(q: Question) -> str:
    return trend(*[scalar_steps(_numbers(q, v))[0].gain for v in q.values])


def one_bin_eighth_gain(q: Question) -> str:
    """K at the eighth report; ``same`` within 1 %."""
    return trend(*[scalar_steps(_numbers(q, v), 8)[7].gain for v in q.values], rtol=0.01)


def neighbour_gain_sign(q: Question) -> str:
    """Sign of the gain on the 500 ft bin of the second report (on the 0 ft bin)."""
    k = float(two_bin_snapshots(_numbers(q, q.values[0]))[1].K[1, 0])
    return "zero" if abs(k) < 1e-12 else ("negative" if k < 0 else "positive")


# --- mass -------------------------------------------------------------------------------------


@functools.cache
def _climb():  # the simulated segment, once
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "climb.csv"
        simulate_climb("B737", 60_000.0, 0.96, duration_s=120, seed=2).to_csv(path, index=False)
        flight = load_flight(path)
    return climb_segment(flight, flight.aircraft[0])


def _mass_runs(q: Question, value: str, seeds: tuple[int, ...] = (0,)) -> list[list]:
    fields = {f.name for f in dataclasses.fields(MassSettings)}
    changes: dict[str, Any] = {"particles": MASS_PARTICLES}
    changes.update({k: _number(v) for k, v in q.extra.items() if k in fields})
    changes[q.control] = _number(value)
    if "particles" in changes:
        changes["particles"] = int(changes["particles"])
    s = dataclasses.replace(MassSettings(), **changes)
    seg = _climb()
    params = FilterParams.from_settings(s, performance("B737"), noise_model(
        s.noise_model if s.noise_model in ("n1", "n2", "n3", "n4") else "n2"))
    return [list(run_mass_filter(seg.observations, params, seed)) for seed in seeds]


def _median_over_seeds(q: Question, value: str, of: Callable[[list], float]) -> float:
    return float(np.median([of(run) for run in _mass_runs(q, value, MASS_SEEDS)]))


def mean_ess(q: Question) -> str:
    """Trend of the run's mean ESS (median over ``MASS_SEEDS``)."""
    return trend(*[_median_over_seeds(q, v, lambda r: float(np.mean([s.ess for s in r])))
                   for v in q.values])


def final_sigma(q: Question) -> str:
    """Trend of the final mass σ (median over ``MASS_SEEDS``)."""
    return trend(*[_median_over_seeds(q, v, lambda r: r[-1].mass_std_kg) for v in q.values])


def final_estimate(q: Question) -> str:
    """``same`` when the final mean and σ are identical at every seed of ``MASS_SEEDS`` (the
    same seed on both sides: a setting the filter ignores changes no number), else the trend
    of the median σ."""
    a, b = ([r[-1] for r in _mass_runs(q, v, MASS_SEEDS)] for v in q.values)
    if all((x.mass_mean_kg, x.mass_std_kg) == (y.mass_mean_kg, y.mass_std_kg)
           for x, y in zip(a, b, strict=True)):
        return "same"
    return trend(float(np.median([x.mass_std_kg for x in a])),
                 float(np.median([y.mass_std_kg for y in b])))


SEED_SPREAD_FACTOR = 2.5  # "beyond": the move is this many times what another seed does


def against_seeds(q: Question) -> str:
    """How far the final mean moves between the two values, against what another seed moves
    it: the median over ``SPREAD_SEEDS`` of |m_a(s) − m_b(s)| (same seed, the two values)
    against the median over seed pairs of |m_a(s) − m_a(s′)|. ``within`` up to
    ``SEED_SPREAD_FACTOR`` times. Measured over 20 seeds with numpy's default and its baseline
    SIMD kernels, multinomial against systematic: 0.5 and 0.3 for seeds 0–7, at most 1.7 over
    3,000 other sets of 8 of the 20; one seed against three seeds' σ, as this measure once was,
    failed for one seed in five."""
    a, b = ([r[-1].mass_mean_kg for r in _mass_runs(q, v, SPREAD_SEEDS)] for v in q.values)
    moved = float(np.median(np.abs(np.subtract(a, b))))
    if moved == 0.0:
        return "same"
    spread = float(np.median([abs(x - y) for i, x in enumerate(a) for y in a[i + 1:]]))
    return "within" if moved <= SEED_SPREAD_FACTOR * spread else "beyond"


def steps_resampling(q: Question) -> str:
    """``all``, ``some`` or ``none`` of the steps after the first, over ``MASS_SEEDS``'s runs."""
    done = [bool(s.extra.get("resampled", True))
            for run in _mass_runs(q, q.values[0], MASS_SEEDS) for s in run[1:]]
    return "all" if all(done) else ("some" if any(done) else "none")


def eta_range(q: Question) -> str:
    """[η_min, 1] of eq. 27 at the mass named (``mtow``, ``oew`` or kg) of a B737."""
    perf = performance("B737")
    v = q.values[0]
    m = {"mtow": perf.mtow_kg, "oew": perf.oew_kg}.get(v) or float(v)
    lo = 1.0 - 0.2 * (perf.mtow_kg - m) / (perf.mtow_kg - perf.oew_kg)
    return f"[{lo:g}, 1]"


MEASURES: dict[str, Callable[[Question], str]] = {
    "gain of a report 20 NM away": gain_far,
    "growth of √P over a minute without reports": sigma_growth,
    "C of a report": c_of_report,
    "step of the estimate towards a report on the own track": step_towards_report,
    "estimate over a minute without reports": without_reports,
    "mean effective sample size": mean_ess,
    "final mass σ": final_sigma,
    "final mass estimate and σ": final_estimate,
    "final mass against the seed spread": against_seeds,
    "η range at a mass": eta_range,
    "one-bin gain at the first report": one_bin_first_gain,
    "one-bin gain at the eighth report": one_bin_eighth_gain,
    "gain on the 500 ft bin of a report on the 0 ft bin": neighbour_gain_sign,
    "steps that resample": steps_resampling,
}


def observed_effect(q: Question) -> str:
    """What the core does for question ``q`` (KeyError naming the measures for an unknown one)."""
    try:
        measure = MEASURES[q.measure]
    except KeyError:
        raise KeyError(f"{q.source}: unknown measure {q.measure!r}; measures: "
                       + "; ".join(MEASURES)) from None
    return measure(q)
