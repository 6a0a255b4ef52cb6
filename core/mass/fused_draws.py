"""The compiled step's standard normals on two threads: the numbers of ``kernel.gaussian``.

``kernel.gaussian`` (Box–Muller from float32 uniforms) is a fifth of a 1M-particle step, one
thread drawing 6N uniforms and taking their log, cos and sin. Here the work is split in two
halves, the second on a worker thread (numpy releases the GIL in its generators and ufuncs):

- uniforms: PCG64 makes a float32 from each 32-bit half of a 64-bit draw, so the second half
  of the uniforms comes from a copy of the generator advanced by a quarter of them
  (``PCG64.advance``), and the caller's generator ends where the copy ends: the same uniforms,
  and the same generator state after, as one ``rng.random`` call;
- the radius √(−2 log(1 − u₁)) and cos, sin of 2π u₂: element-wise numpy, the same bits in
  any split.

Anything else falls back to ``kernel.gaussian``: another bit generator, a PCG64 holding half a
64-bit draw (none of the filter's draws leaves one), one numba thread (``NUMBA_NUM_THREADS=1``,
the one setting for all the step's threads), fewer than 2¹⁸ numbers.
``tests/core/mass/test_fused.py`` checks the numbers and the state after against it.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

import core.mass.fused as fused
from core.mass.kernel import gaussian
from core.mass.params import DTYPE

MIN_SPLIT = 1 << 18  # numbers; below, the worker costs more than it gives
_POOL = ThreadPoolExecutor(max_workers=1, thread_name_prefix="normals")


def _splittable(rng: np.random.Generator, n: int) -> bool:
    bg = rng.bit_generator
    return (type(bg) is np.random.PCG64 and not bg.state["has_uint32"] and n >= MIN_SPLIT
            and fused.threads() > 1)


def _uniforms(rng: np.random.Generator, m: int) -> np.ndarray:
    """``rng.random(m, dtype=float32)`` (m even), the second half drawn on the worker."""
    bg = rng.bit_generator
    u = np.empty(m, dtype=DTYPE)
    a = (m // 4) * 2  # even: the first part ends on a whole 64-bit draw
    ahead = np.random.PCG64()
    ahead.state = bg.state  # type: ignore[assignment]
    ahead.advance(a // 2)  # a float32 uniforms use a / 2 draws
    rest = _POOL.submit(np.random.Generator(ahead).random, m - a, DTYPE, u[a:])
    rng.random(a, DTYPE, u[:a])
    rest.result()
    bg.state = ahead.state
    return u


def normals(rng: np.random.Generator, n: int) -> np.ndarray:
    """``kernel.gaussian(rng, n)``: the same numbers, and ``rng`` left in the same state."""
    half = (n + 1) // 2
    if not _splittable(rng, 2 * half):
        return gaussian(rng, n)
    u = _uniforms(rng, 2 * half)
    r, theta = u[:half], u[half:]
    out = np.empty(2 * half, dtype=DTYPE)
    cos, sin = out[:half], out[half:]

    def part(s: slice) -> None:  # kernel.gaussian's operations on one slice
        x, t = r[s], theta[s]
        np.subtract(DTYPE(1.0), x, out=x)
        np.log(x, out=x)
        x *= DTYPE(-2.0)
        np.sqrt(x, out=x)
        t *= DTYPE(2.0 * np.pi)
        np.cos(t, out=cos[s])
        np.sin(t, out=sin[s])
        cos[s] *= x
        sin[s] *= x

    q = half // 2
    second = _POOL.submit(part, slice(q, half))
    part(slice(0, q))
    second.result()
    return out[:n]
