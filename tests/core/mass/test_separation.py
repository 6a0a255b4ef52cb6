"""Does a segment separate m and η (core.mass.separation)? The rule on hand-made profiles, and
on the bundled sample: its 16-s take-off does not, its 119-s climb does."""

from __future__ import annotations

import numpy as np
import pytest

from core import load_flight
from core.mass import MassSettings, SegmentPosterior, prepare_mass_run, segment_separation
from core.mass.separation import PROFILE_DROP, UNSEPARATED_SHARE, separation_of
from tests.conftest import SAMPLES

OEW, MTOW, CELLS = 40_000.0, 70_000.0, 30


def _posterior(profile: np.ndarray) -> SegmentPosterior:
    """A grid whose best η at each mass has log-likelihood ``profile``; the other η nodes are
    10 nats lower, or not finite."""
    edges = np.linspace(OEW, MTOW, CELLS + 1)
    masses = 0.5 * (edges[1:] + edges[:-1])
    ll = np.stack([profile - 10.0, profile, np.full(CELLS, -np.inf)], axis=1)
    w = np.exp(ll - ll[np.isfinite(ll)].max())
    return SegmentPosterior(masses_kg=masses, eta=np.tile([0.9, 0.95, 1.0], (CELLS, 1)),
                            log_likelihood=ll, prior=np.ones_like(ll), weights=w / w.sum())


def test_the_rule_on_hand_made_profiles() -> None:
    flat = separation_of(_posterior(np.zeros(CELLS)), 16.0)
    assert not flat.separated and flat.share == 1.0
    assert (flat.lowest_kg, flat.highest_kg) == (OEW, MTOW)  # the cells' edges
    assert "16-s segment does not separate m and η" in flat.note()
    assert "40,000–70,000 kg (100 % of OEW–MTOW)" in flat.note()
    assert flat.short().startswith("the 16-s segment does not separate m and η")
    masses = _posterior(np.zeros(CELLS)).masses_kg
    sigma = 2_000.0  # a profile of a Gaussian likelihood: within 1.92 nats is ±1.96 σ
    peaked = separation_of(_posterior(-0.5 * ((masses - 55_000.0) / sigma) ** 2), 120.0)
    inside = np.abs(masses - 55_000.0) <= sigma * np.sqrt(2 * PROFILE_DROP)
    assert peaked.share == pytest.approx(inside.mean()) and peaked.share < UNSEPARATED_SHARE
    assert peaked.separated and peaked.note() == "" == peaked.short()
    assert peaked.lowest_kg == pytest.approx(masses[inside].min() - 500.0)
    flat_post = _posterior(np.zeros(CELLS))
    nothing = SegmentPosterior(flat_post.masses_kg, flat_post.eta,
                               np.full_like(flat_post.log_likelihood, -np.inf), flat_post.prior,
                               flat_post.weights)
    assert separation_of(nothing, 10.0) is None  # no node fits the data at all
    one_end = separation_of(_posterior(np.where(masses > 52_000.0, 0.0, -5.0)), 60.0)
    assert not one_end.separated and one_end.lowest_kg == pytest.approx(52_000.0)  # 60 %
    assert one_end.to_json()["masses_fitting_kg"] == [one_end.lowest_kg, MTOW]


@pytest.fixture(scope="module")
def sample():
    return load_flight(SAMPLES / "sample.csv")


def test_the_sample_take_off_does_not_separate_them_and_its_long_climb_does(sample) -> None:
    """The sample's 16-s take-off: every mass of OEW–MTOW fits it within 1.92 nats. Its 119-s
    climb, from 1,500 ft at rising speed, keeps under a third of the range."""
    runs = {c: prepare_mass_run(sample, MassSettings(particles=1000, segment_choice=c))
            for c in ("auto", "longest")}
    assert runs["auto"].segment_choice == "takeoff"
    short = segment_separation(runs["auto"].segment.observations, runs["auto"].params)
    long = segment_separation(runs["longest"].segment.observations, runs["longest"].params)
    assert short is not None and not short.separated and short.share > 0.9
    assert long is not None and long.separated and long.share < 0.4
    assert 55_000 < long.lowest_kg < 60_000 < long.highest_kg < 66_000  # the truth: 60,000
    assert segment_separation(runs["auto"].segment.observations[:1], runs["auto"].params) is None
