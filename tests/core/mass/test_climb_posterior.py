"""The whole climb's posterior: its closed-form combination against the exact product of the
pieces' likelihoods, its piece-to-piece thrust error (given, or weighed by the evidence:
recovered from pieces drawn with a known spread), and its answer on a climb flown with openap's
physics (not the filter's tables)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core.errors import ParameterError
from core.mass import climb_posterior, pieces_posterior, prepare_mass_run
from core.mass.climb_posterior import (
    PIECE_ERROR_GRID,
    combine_over_piece_errors,
    combine_pieces,
    combined_log_likelihood,
)
from core.mass.segment import per_second, successive_windows
from core.mass.segment_posterior import SegmentPosterior
from scripts.evaluate_mass import (
    SIM_CASES,
    SIM_PIECE_THRUST_ERROR,
    SIM_THRUST_ERROR,
    SimCase,
    _climb,
    simulate_case,
)

C550_CAS = SimCase("C550 220 kt CAS hold", "C550", 6000.0, 0.98,
                   _climb(8000.0, 220.0, hold="speed"))


@pytest.fixture(scope="module")
def c550_pieces():
    """Three 120-s pieces of a C550 CAS-hold climb (no fuel term: the shapes are compared)."""
    flight = simulate_case(C550_CAS, duration_s=360)
    sec, _ = per_second(flight, next(iter(flight.aircraft)))
    t = sec["t"].to_numpy()
    runs = [prepare_mass_run(flight, segment=(float(t[a]), float(t[b - 1])), thrust_error=0.02,
                             particles=1000) for a, b in successive_windows(sec)]
    assert len(runs) == 3
    singles = [pieces_posterior([(r.segment.observations, None)], r.params, 20) for r in runs]
    return runs, singles


def test_closed_form_combination_is_the_product_of_the_pieces(c550_pieces) -> None:
    """With σ_piece 0 the quadratic combination gives the exact sum of the pieces' EKF
    log-likelihoods (evaluated jointly on a common grid): the same mass and spread."""
    runs, singles = c550_pieces
    exact = pieces_posterior([(r.segment.observations, None) for r in runs], runs[0].params, 20)
    combined = combine_pieces(singles, runs[0].params, 0.0)
    assert combined.mass_kg == pytest.approx(exact.mass_kg, rel=0.003)
    assert combined.mass_std_kg == pytest.approx(exact.mass_std_kg, rel=0.1)
    # and the joint is not one piece's answer: it is narrower than every piece alone
    assert exact.mass_std_kg < 0.8 * min(s.mass_std_kg for s in singles)


def test_piece_to_piece_thrust_error_widens_toward_the_prior(c550_pieces) -> None:
    """The larger σ_piece, the less the pieces' crossing says: the spread grows."""
    runs, singles = c550_pieces
    stds = [combine_pieces(singles, runs[0].params, s).mass_std_kg for s in (0.0, 0.01, 0.1)]
    assert stds[0] < stds[1] < stds[2]


@pytest.mark.parametrize("sigma", [0.005, 0.06])
def test_pieces_that_all_say_one_eta_peak_there(sigma: float) -> None:
    """Sixteen pieces whose likelihoods all peak at η* = 0.95 (width 0.001): with δ_k
    integrated out the climb's likelihood peaks at η* too, whatever σ_piece (hand-worked: a
    sum of equal quadratics in η with one variance, 1/c + σ²). An error whose variance grew
    with η, η (1 + δ_k), would peak below η*, by about η* σ² (0.0034 at σ_piece 0.06)."""
    c = np.full(3, 1.0 / 0.001 ** 2)
    fits = [(np.zeros(3), np.full(3, 0.95), c)] * 16
    eta = np.broadcast_to(np.linspace(0.90, 1.0, 100_001), (3, 100_001))
    ll = combined_log_likelihood(fits, eta, sigma)
    assert eta[0, ll[0].argmax()] == pytest.approx(0.95, abs=2e-6)
    at_peak = ll[0].max()  # and the hand-worked height: 16 × (−½ ln(1 + c σ²))
    assert at_peak == pytest.approx(-8.0 * np.log(1.0 + c[0] * sigma ** 2), rel=1e-9)


def test_pieces_that_say_nothing_about_the_mass_do_not_move_it() -> None:
    """Twelve pieces with one and the same ridge (η* rising with the mass, as a climb's do)
    carry no evidence on where along it the aircraft is: the climb's likelihood at its best η
    is the same at every mass. One whose variance grew with η (or with η* along the ridge)
    would fall toward the heavy end by about 12 ln η*: a pull toward a light mass."""
    masses = np.linspace(40_000.0, 70_000.0, 31)
    ridge = 0.85 + 0.15 * (masses - masses[0]) / (masses[-1] - masses[0])
    c = np.full(len(masses), 1.0 / 0.002 ** 2)
    fits = [(np.zeros(len(masses)), ridge, c)] * 12
    eta = ridge[:, None] + np.linspace(-0.05, 0.05, 2_001)[None, :]
    best = combined_log_likelihood(fits, eta, 0.02).max(axis=1)
    np.testing.assert_allclose(best, best[0], rtol=0, atol=1e-9)


def synthetic_pieces(params, spread: float, pieces: int, seed: int) -> tuple[
        list[SegmentPosterior], float]:
    """Pieces whose ridges cross at the middle mass and η 0.95, each piece's η moved by
    δ_k ~ N(0, ``spread``²) (the model's additive error): exact quadratic log-likelihoods in
    η per mass row, slopes of the ridges drawn apart (not an EKF: the combination alone is
    tested). Returns them and the mass where the ridges cross."""
    rng = np.random.default_rng(seed)
    perf = params.perf
    masses = np.linspace(perf.oew_kg, perf.mtow_kg, 40)
    mid, span = 0.5 * (perf.oew_kg + perf.mtow_kg), perf.mtow_kg - perf.oew_kg
    eta = np.broadcast_to(np.linspace(0.5, 1.4, 401), (len(masses), 401)).copy()
    posts = []
    for _ in range(pieces):
        slope = rng.uniform(0.05, 0.4)  # η per span of mass along this piece's ridge
        ridge = 0.95 + rng.normal(0.0, spread) + slope * (masses - mid) / span
        ll = -0.5 * ((eta - ridge[:, None]) / 0.004) ** 2
        posts.append(SegmentPosterior(masses, eta, ll, np.ones_like(ll), np.ones_like(ll)))
    return posts, mid


@pytest.mark.parametrize("spread", [0.0, 0.02, 0.06])
def test_the_evidence_recovers_a_known_piece_to_piece_spread(c550_pieces, spread: float) -> None:
    """Pieces drawn with a known σ_piece: the evidence's weight lies within a factor of two of
    it (at 0: on the grid's floor), on each of three seeds."""
    runs, _ = c550_pieces
    for seed in range(3):
        posts, _ = synthetic_pieces(runs[0].params, spread, pieces=30, seed=seed)
        _, weights = combine_over_piece_errors(posts, runs[0].params)
        assert sum(weights.values()) == pytest.approx(1.0)
        near = sum(w for s, w in weights.items()
                   if (s == min(PIECE_ERROR_GRID) if spread == 0.0
                       else spread / 2 <= s <= 2 * spread))
        assert near > 0.9, (seed, weights)


def test_a_fixed_piece_error_that_is_too_small_is_overconfident(c550_pieces) -> None:
    """Where the pieces' thrust differs by 6 % and the combination is told 0, its ±2σ misses
    the crossing on (nearly) every seed; weighed by the evidence it covers it on as many seeds
    as the combination given the true 6 %, and on most."""
    runs, _ = c550_pieces
    params = runs[0].params
    covered = {"zero": 0, "true": 0, "evidence": 0}
    for seed in range(10):
        posts, truth = synthetic_pieces(params, 0.06, pieces=12, seed=seed)
        for name, post in (("zero", combine_pieces(posts, params, 0.0)),
                           ("true", combine_pieces(posts, params, 0.06)),
                           ("evidence", combine_over_piece_errors(posts, params)[0])):
            covered[name] += abs(post.mass_kg - truth) <= 2.0 * post.mass_std_kg
    assert covered["zero"] <= 1
    assert covered["evidence"] >= max(7, covered["true"] - 1), covered


def test_a_grid_of_one_piece_error_is_that_combination(c550_pieces) -> None:
    """The evidence's combination over a grid of one σ_piece is :func:`combine_pieces` at it
    (on a wider η grid: to a small share of the spread)."""
    runs, singles = c550_pieces
    for sigma in (0.0, 0.005, 0.06):
        one = combine_pieces(singles, runs[0].params, sigma)
        mixed, weights = combine_over_piece_errors(singles, runs[0].params, grid=(sigma,))
        assert weights == {sigma: 1.0}
        assert mixed.mass_kg == pytest.approx(one.mass_kg, abs=0.02 * one.mass_std_kg)
        assert mixed.mass_std_kg == pytest.approx(one.mass_std_kg, rel=0.02)


@pytest.mark.parametrize("piece_error", [0.005, None])
def test_whole_climb_finds_the_c550_mass_that_one_segment_cannot(piece_error) -> None:
    """A 15-minute CAS-hold climb flown with openap's own physics (thrust at the actual climb
    rate, fuel burnt by FuelFlow.at_thrust): the whole climb's posterior, at σ_piece 0.005 and
    with σ_piece from its evidence, is within 3 % of the lift-off mass and covers it, and is
    nearer than the first piece alone (which sits where the prior puts it on its ridge)."""
    flight = simulate_case(C550_CAS, duration_s=900)
    post = climb_posterior(flight, thrust_error=0.02, piece_thrust_error=piece_error, masses=30)
    assert post.piece_thrust_error == piece_error
    if piece_error is None:  # openap's engine is the filter's: the evidence says so
        assert post.likeliest_piece_error == min(PIECE_ERROR_GRID)
        assert set(post.piece_error_weights) == set(PIECE_ERROR_GRID)
        assert "from the climb's evidence: likeliest 0.005" in post.piece_error_words()
        flat = dataclasses.replace(post, piece_error_weights=dict.fromkeys(PIECE_ERROR_GRID,
                                                                           1 / 8))
        assert "does not tell" in flat.piece_error_words()
        again = post.at_piece_error(0.005)  # the pieces recombined, no EKF rerun
        assert again.mass_kg == pytest.approx(
            combine_pieces(post.piece_posteriors, post.params, 0.005).mass_kg)
    assert post.truth_mass_kg == pytest.approx(6000.0)
    assert len(post.pieces) >= 6
    assert abs(post.mass_kg / post.truth_mass_kg - 1.0) < 0.03
    assert abs(post.mass_kg - post.truth_mass_kg) <= 2.0 * post.mass_std_kg
    assert np.all(np.diff(post.fuel_kg) > 0)  # fuel burnt accumulates along the pieces
    first = prepare_mass_run(flight, segment=post.pieces[0], thrust_error=0.02, particles=1000)
    one = pieces_posterior([(first.segment.observations, None)], first.params, 30)
    assert abs(post.mass_kg - 6000.0) < abs(one.mass_kg - 6000.0)


@pytest.mark.parametrize("name", ["B737 1500 ft/min for 6 min, ISA, no NAC",
                                  "A320 2000 ft/min for 6 min, ISA, NAC",
                                  "C550 2000 ft/min for 6 min, ISA+15, NAC"])
def test_six_minute_rate_held_climbs_within_3_percent(name: str) -> None:
    """The evaluation's 6-minute climbs held at 1,500–2,000 ft/min, one per type (ISA and
    ISA+15 with the temperature column, with and without NACp/NACv), as the evaluation runs
    them: within 3 % of the mass at the start and covered."""
    case = next(c for c in SIM_CASES if c.name == name)
    post = climb_posterior(simulate_case(case), thrust_error=SIM_THRUST_ERROR,
                           piece_thrust_error=SIM_PIECE_THRUST_ERROR)
    assert len(post.pieces) == 3
    assert abs(post.mass_kg / post.truth_mass_kg - 1.0) < 0.03
    assert abs(post.mass_kg - post.truth_mass_kg) <= 2.0 * post.mass_std_kg


def test_a_negative_piece_error_is_refused() -> None:
    flight = simulate_case(C550_CAS, duration_s=200)
    with pytest.raises(ParameterError, match="piece thrust error"):
        climb_posterior(flight, piece_thrust_error=-0.1)


def test_fuel_flow_at_each_mass_of_the_grid() -> None:
    """The fuel burnt is openap's at each mass of the grid: one call for an array of masses is
    the calls for each, a heavier aircraft burns more, and the chunks that bound a call's size
    change nothing."""
    from core.mass.climb_posterior import fuel_flow_by_mass
    from core.mass.whole_climb import fuel_flow_kg_s

    flight = simulate_case(C550_CAS, duration_s=200)
    sec, _ = per_second(flight, next(iter(flight.aircraft)))
    masses = np.array([4000.0, 5000.0, 6500.0])
    flow = fuel_flow_kg_s("C550", sec, masses)
    assert flow.shape == (3, len(sec))
    for row, m in zip(flow, masses, strict=True):
        np.testing.assert_allclose(row, fuel_flow_kg_s("C550", sec, float(m)), rtol=1e-12)
    assert np.all(np.diff(np.nansum(flow, axis=1)) > 0)
    np.testing.assert_array_equal(fuel_flow_by_mass("C550", sec, masses, cells=len(sec)),
                                  fuel_flow_by_mass("C550", sec, masses))


def test_fuel_per_mass_the_same_for_every_mass_is_one_fuel(c550_pieces) -> None:
    """A piece's fuel given per mass of the grid, the same at each, is that one fuel."""
    runs, _ = c550_pieces
    obs = runs[0].segment.observations
    fuel = np.linspace(0.0, 30.0, len(obs))
    one = pieces_posterior([(obs, fuel)], runs[0].params, 20)
    per_mass = pieces_posterior([(obs, np.tile(fuel, (20, 1)))], runs[0].params, 20)
    np.testing.assert_allclose(per_mass.log_likelihood, one.log_likelihood, rtol=1e-12)
    assert per_mass.mass_kg == pytest.approx(one.mass_kg, rel=1e-12)
