"""The step's normals (core.mass.normals): numpy's Philox streams, arithmetic ln, cos and sin
checked over every input they take, and the compiled draws equal to the numpy reference."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ndtr

from core.mass import fused, normals
from core.mass.normals import CHUNK, PER_PARTICLE, step_normals

KEY = np.array([0x0123456789ABCDEF, 42], dtype=np.uint64)
ALL = np.arange(1 << 24, dtype=np.uint32)  # every 24-bit integer a word gives
compiled = pytest.mark.skipif(not fused.AVAILABLE, reason="numba not installed")


def test_words_are_numpy_s_philox_stream_per_chunk() -> None:
    """A chunk's words give the uniforms of numpy's own Philox generator for that counter."""
    for chunk in (0, 3):
        words = normals.philox_words(KEY, chunk, 1001)
        gen = np.random.Generator(np.random.Philox(key=KEY, counter=[0, chunk, 0, 0]))
        expected = gen.random(1001, dtype=np.float32)
        np.testing.assert_array_equal((words >> 8).astype(np.float32) * np.float32(2.0 ** -24),
                                      expected)
    assert not np.array_equal(normals.philox_words(KEY, 0, 64), normals.philox_words(KEY, 1, 64))


def test_log_within_three_ulps_of_float64_over_every_input() -> None:
    got = normals.log_one_minus(ALL).astype(np.float64)
    exact = np.log1p(-ALL.astype(np.float64) * 2.0 ** -24)
    assert got[0] == 0.0
    ulp = np.spacing(np.abs(exact[1:]).astype(np.float32)).astype(np.float64)
    assert np.max(np.abs(got[1:] - exact[1:]) / ulp) < 3.0


def test_cos_sin_within_2e_7_over_every_input() -> None:
    c, s = normals.cos_sin_turn(ALL)
    angle = 2.0 * np.pi * ALL.astype(np.float64) * 2.0 ** -24
    assert np.max(np.abs(c - np.cos(angle))) < 2e-7
    assert np.max(np.abs(s - np.sin(angle))) < 2e-7
    x = np.random.default_rng(0).uniform(-100.0, 100.0, 1_000_000).astype(np.float32)
    c, s = normals.cos_sin(x)
    assert np.max(np.abs(c - np.cos(x.astype(np.float64)))) < 3e-7
    assert np.max(np.abs(s - np.sin(x.astype(np.float64)))) < 3e-7


def test_normals_are_standard_normal_and_independent() -> None:
    n = 400_000
    z = step_normals(KEY, n)
    assert z.shape == (PER_PARTICLE, n) and z.dtype == np.float32
    flat = np.sort(z.ravel().astype(np.float64))
    ks = np.max(np.abs(ndtr(flat) - np.arange(1, flat.size + 1) / flat.size))
    assert ks * np.sqrt(flat.size) < 1.95  # Kolmogorov: P(exceeded) ≈ 0.001
    assert abs(flat.mean()) < 5 / np.sqrt(flat.size)
    assert abs(flat.var() - 1.0) < 5 * np.sqrt(2 / flat.size)
    corr = np.corrcoef(z)  # the six normals of a particle (the pairs of one Box–Muller)
    assert np.max(np.abs(corr - np.eye(PER_PARTICLE))) < 5 / np.sqrt(n)
    assert np.abs(z).max() < np.sqrt(2.0 * 24.0 * np.log(2.0)) + 1e-4  # the tails' end


def test_a_particle_s_normals_depend_on_its_chunk_only() -> None:
    """Chunk c's numbers are its own stream: the first particles' normals are the same for
    any number of particles, and another key or step gives others."""
    big = step_normals(KEY, 2 * CHUNK + 77)
    np.testing.assert_array_equal(step_normals(KEY, CHUNK + 5), big[:, :CHUNK + 5])
    other = step_normals(np.array([KEY[0], KEY[1] + 1], dtype=np.uint64), 100)
    assert not np.any(other == big[:, :100])


@compiled
@pytest.mark.parametrize("n", [1, 5, 1023, 1025, 2 * CHUNK + 3 * normals.SUB + 7])
def test_compiled_draws_equal_the_numpy_reference(n: int) -> None:
    np.testing.assert_array_equal(normals.compiled_step_normals(KEY, n), step_normals(KEY, n))


@compiled
def test_compiled_box_muller_equals_numpy_over_every_input() -> None:
    """Every 24-bit radius and angle, with the low 8 bits (unused) set at random."""
    low = np.random.default_rng(1).integers(0, 256, ALL.size, dtype=np.uint32)
    words = np.empty(2 * ALL.size, dtype=np.uint32)
    words[0::2] = (ALL << np.uint32(8)) | low
    words[1::2] = (ALL[::-1] << np.uint32(8)) | low[::-1]
    np.testing.assert_array_equal(normals.compiled_box_muller(words), normals.box_muller(words))
    x = np.random.default_rng(2).uniform(-30.0, 30.0, 100_000).astype(np.float32)
    for a, b in zip(normals.compiled_cos_sin(x), normals.cos_sin(x), strict=True):
        np.testing.assert_array_equal(a, b)
