"""The filter step's standard normals: Philox counters, Box–Muller in float32 arithmetic.

Each step draws a key of two 64-bit words from the run's seeded generator. The particles are
cut into chunks of ``CHUNK``; chunk c's numbers are the stream of Philox4x64-10 (Salmon et
al. 2011, "Parallel random numbers: as easy as 1, 2, 3", SC'11) with that key and the counter
(·, c, 0, 0): numpy's ``np.random.Philox(key=key, counter=[0, c, 0, 0])``, whose first block
is counter 1. So a chunk's numbers depend on (seed, step, chunk) only: the compiled pass
(``core.mass.fused``) draws them inside its loop on every core, and a run is the same for
any number of threads.

Each 64-bit output gives two 32-bit words, its low half first (numpy's ``next_uint32``); a
word's top 24 bits k give the uniform k 2⁻²⁴ of numpy's ``random(dtype=float32)``. Particle
i of a chunk takes the words 6i … 6i+5, in pairs (radius, angle): Box–Muller,
r = √(−2 ln(1 − u₁)), (r cos 2πu₂, r sin 2πu₂), the normals (v_z, w_x, w_y, kernel m,
kernel η, ψ) of ``filter.step``.

ln, cos and sin are written here in float32 arithmetic (+, −, ×, ÷, √, exact bit operations),
not taken from a maths library: numpy's SIMD functions and the C library's differ in the last
bit, and the compiled pass and its numpy reference must give the same bits.

- ln(1 − u) = ln j − 24 ln 2 with the integer j = 2²⁴ − k: j = 2^e m, m in [√½, √2), and
  ln m = 2 atanh s, s = (m − 1)/(m + 1), by its series to s¹¹ (|s| ≤ 0.172);
- cos, sin of k quarter-turn-reduced by integer arithmetic to |x| ≤ π/4, then their Taylor
  series to x⁹ and x¹⁰; :func:`cos_sin` reduces any angle by π/2 in three parts (Cody–Waite).

Exhaustively checked over all 2²⁴ inputs against float64 (``tests/core/mass/test_normals.py``):
within 3 float32 ulps of ln, and 2e-7 of cos and sin. The tails end at √(2·24 ln 2) = 5.77 σ.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from core.mass.exp32 import horner

try:  # optional: the numpy functions are the reference
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None  # type: ignore[assignment]

F32 = np.float32
U32 = np.uint32
# Particles per chunk: each has its own Philox stream, and the compiled pass's sums are kept
# per chunk, so that a seeded run does not depend on the number of threads.
CHUNK = 1 << 16
PER_PARTICLE = 6  # normals (and 32-bit words) a particle takes per step
SUB = 1024  # particles per sub-block of the compiled pass (its draws stay in L1 cache)

# Philox4x64-10 (Salmon et al. 2011, Table 2): multipliers and Weyl key increments
_M0 = np.uint64(0xD2E7470EE14C6C93)
_M1 = np.uint64(0xCA5A826395121157)
_W0 = np.uint64(0x9E3779B97F4A7C15)
_W1 = np.uint64(0xBB67AE8584CAA73B)
_LOW = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)
_M0L, _M0H, _M1L, _M1H = _M0 & _LOW, _M0 >> _S32, _M1 & _LOW, _M1 >> _S32

# ln: 2/(2k+1) of 2 atanh s; ln 2 in two parts, the first exact times any exponent here
_ATANH = tuple(F32(2.0 / (2 * k + 1)) for k in range(6))  # 2, 2/3, …, 2/11
_LN2_HI, _LN2_LO = F32(0.693359375), F32(-2.12194440e-4)
_SQRT2 = F32(np.sqrt(2.0))
_HALVINGS = tuple((F32(2.0 ** b), F32(2.0 ** -b), F32(b)) for b in (16, 8, 4, 2, 1))
_TURN = F32(2.0 * np.pi / (1 << 24))  # radians per step of the 24-bit angle
# Taylor coefficients of sin (x³ … x⁹) and cos (x² … x¹⁰)
_SIN = tuple(F32((-1) ** k / float(np.prod(np.arange(1, 2 * k + 2)))) for k in range(1, 5))
_COS = tuple(F32((-1) ** k / float(np.prod(np.arange(1, 2 * k + 1)))) for k in range(1, 6))
# π/2 in three parts (the first two with trailing zero bits) and 2/π
_PIO2 = (F32(1.5703125), F32(4.83751296997070312500e-4), F32(7.54978995489188216e-8))
_TWO_OVER_PI = F32(2.0 / np.pi)


def philox_words(key: np.ndarray, chunk: int, count: int) -> np.ndarray:
    """The first ``count`` 32-bit words of chunk ``chunk``'s stream (numpy's Philox)."""
    raw = np.random.Philox(key=np.asarray(key, dtype=np.uint64),
                           counter=[0, chunk, 0, 0]).random_raw((count + 1) // 2)
    words = np.empty(2 * raw.size, dtype=U32)
    words[0::2] = raw & _LOW
    words[1::2] = raw >> _S32
    return words[:count]


def log_one_minus(k: np.ndarray) -> np.ndarray:
    """ln(1 − k 2⁻²⁴) (float32) for the integers 0 ≤ k < 2²⁴."""
    m = (U32(1 << 24) - np.asarray(k, dtype=U32)).astype(F32)  # j = 1 … 2²⁴, exact
    f = np.full_like(m, F32(-24.0))
    for limit, scale, bits in _HALVINGS:  # j = 2^e m, m in [1, 2): exact scalings by 2^-b
        up = m >= limit
        m = np.where(up, m * scale, m)
        f = np.where(up, f + bits, f)
    up = m > _SQRT2
    m = np.where(up, m * F32(0.5), m)
    f = np.where(up, f + F32(1.0), f)
    s = (m - F32(1.0)) / (m + F32(1.0))
    ln_m = horner(s * s, _ATANH) * s
    return f * _LN2_HI + (ln_m + f * _LN2_LO)


def _quarter(x: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos, sin of x + q π/2 (|x| ≤ π/4; q float32 integers, 0 … 4)."""
    z = x * x
    s = x + x * (z * horner(z, _SIN))
    c = F32(1.0) + z * horner(z, _COS)
    odd = (q == F32(1.0)) | (q == F32(3.0))
    cos, sin = np.where(odd, s, c), np.where(odd, c, s)
    cos = np.where((q == F32(1.0)) | (q == F32(2.0)), -cos, cos)
    sin = np.where((q == F32(2.0)) | (q == F32(3.0)), -sin, sin)
    return cos, sin


def cos_sin_turn(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos, sin of 2π k 2⁻²⁴ (float32) for the integers 0 ≤ k < 2²⁴."""
    t = np.asarray(k, dtype=U32).astype(F32)  # exact
    q = np.floor(t * F32(2.0 ** -22))  # quarter turns
    a = t - q * F32(1 << 22)
    up = a >= F32(1 << 21)  # the nearer quarter: |a| ≤ 2²¹, |x| ≤ π/4
    return _quarter(np.where(up, a - F32(1 << 22), a) * _TURN, np.where(up, q + F32(1.0), q))


def cos_sin(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos, sin of float32 angles |x| < 10⁴ rad (the heading kernel's dψ)."""
    x = np.asarray(x, dtype=F32)
    q = np.floor(x * _TWO_OVER_PI + F32(0.5))
    r = ((x - q * _PIO2[0]) - q * _PIO2[1]) - q * _PIO2[2]
    return _quarter(r, q - F32(4.0) * np.floor(q * F32(0.25)))


def box_muller(words: np.ndarray) -> np.ndarray:
    """Standard normals (float32) from 32-bit words in pairs (radius, angle), two per pair."""
    r = np.sqrt(F32(-2.0) * log_one_minus(words[0::2] >> U32(8)))
    c, s = cos_sin_turn(words[1::2] >> U32(8))
    out = np.empty(words.size, dtype=F32)
    out[0::2] = r * c
    out[1::2] = r * s
    return out


def step_normals(key: np.ndarray, n: int) -> np.ndarray:
    """The 6n normals of one step for n particles, (6, n) in ``filter.step``'s order."""
    out = np.empty((n, PER_PARTICLE), dtype=F32)
    for c, lo in enumerate(range(0, n, CHUNK)):
        m = min(CHUNK, n - lo)
        out[lo:lo + m] = box_muller(philox_words(key, c, PER_PARTICLE * m)).reshape(m, -1)
    return np.ascontiguousarray(out.T)


def step_key(rng: np.random.Generator) -> np.ndarray:
    """The step's Philox key: two 64-bit words from the run's generator."""
    return rng.integers(0, np.iinfo(np.uint64).max, size=2, dtype=np.uint64, endpoint=True)


# ---- the same operations compiled, one element at a time, for core.mass.fused ----

def _philox_blocks(k0: Any, k1: Any, chunk: Any, first: Any, count: Any, out: Any) -> None:
    """Blocks first+1 … first+count of the chunk's stream into out (4 count uint64)."""
    c1 = np.uint64(chunk)
    x0 = np.empty(count, np.uint64)
    x1 = np.empty(count, np.uint64)
    x2 = np.empty(count, np.uint64)
    x3 = np.empty(count, np.uint64)
    for b in range(count):
        x0[b] = np.uint64(first + b + 1)
        x1[b] = c1
        x2[b] = np.uint64(0)
        x3[b] = np.uint64(0)
    a0, a1 = k0, k1
    for _ in range(10):  # the rounds over all blocks at once: the loop over b vectorises
        for b in range(count):
            p0, p2 = x0[b], x2[b]
            lo, hi = p0 & _LOW, p0 >> _S32  # (hi, lo) of M0 · p0 from four 32-bit products
            ll, lh, hl, hh = _M0L * lo, _M0L * hi, _M0H * lo, _M0H * hi
            mid = (ll >> _S32) + (lh & _LOW) + (hl & _LOW)
            hi0 = hh + (lh >> _S32) + (hl >> _S32) + (mid >> _S32)
            lo0 = (mid << _S32) | (ll & _LOW)
            lo, hi = p2 & _LOW, p2 >> _S32
            ll, lh, hl, hh = _M1L * lo, _M1L * hi, _M1H * lo, _M1H * hi
            mid = (ll >> _S32) + (lh & _LOW) + (hl & _LOW)
            hi1 = hh + (lh >> _S32) + (hl >> _S32) + (mid >> _S32)
            lo1 = (mid << _S32) | (ll & _LOW)
            x0[b] = hi1 ^ x1[b] ^ a0
            x1[b] = lo1
            x2[b] = hi0 ^ x3[b] ^ a1
            x3[b] = lo0
        a0 += _W0
        a1 += _W1
    for b in range(count):
        out[4 * b], out[4 * b + 1], out[4 * b + 2], out[4 * b + 3] = x0[b], x1[b], x2[b], x3[b]


def _quarter_scalar(x: Any, q: Any) -> Any:
    z = x * x
    ps = _SIN[3]
    ps = ps * z + _SIN[2]
    ps = ps * z + _SIN[1]
    ps = ps * z + _SIN[0]
    pc = _COS[4]
    pc = pc * z + _COS[3]
    pc = pc * z + _COS[2]
    pc = pc * z + _COS[1]
    pc = pc * z + _COS[0]
    s = x + x * (z * ps)
    c = F32(1.0) + z * pc
    odd = (q == F32(1.0)) | (q == F32(3.0))
    co = s if odd else c
    si = c if odd else s
    co = -co if (q == F32(1.0)) | (q == F32(2.0)) else co
    si = -si if (q == F32(2.0)) | (q == F32(3.0)) else si
    return co, si


def _normal_pair(radius_word: Any, angle_word: Any) -> Any:
    """:func:`box_muller` of one pair of words, operation for operation."""
    m = F32(np.uint32(1 << 24) - (radius_word >> np.uint32(8)))
    f = F32(-24.0)
    for limit, scale, bits in _HALVINGS:  # log_one_minus's exact scalings, unrolled by LLVM
        up = m >= limit
        m = m * scale if up else m
        f = f + bits if up else f
    up = m > _SQRT2
    m = m * F32(0.5) if up else m
    f = f + F32(1.0) if up else f
    s = (m - F32(1.0)) / (m + F32(1.0))
    z = s * s
    pl = _ATANH[5]
    pl = pl * z + _ATANH[4]
    pl = pl * z + _ATANH[3]
    pl = pl * z + _ATANH[2]
    pl = pl * z + _ATANH[1]
    pl = pl * z + _ATANH[0]
    r = np.sqrt(F32(-2.0) * (f * _LN2_HI + (pl * s + f * _LN2_LO)))
    t = F32(angle_word >> np.uint32(8))
    q = np.floor(t * F32(2.0 ** -22))
    a = t - q * F32(1 << 22)
    up = a >= F32(1 << 21)
    a = a - F32(1 << 22) if up else a
    q = q + F32(1.0) if up else q
    c, sn = _quarter_scalar(a * _TURN, q)
    return r * c, r * sn


def _normals_block(k0: Any, k1: Any, chunk: Any, first_block: Any, m: Any, raw: Any,
                   out: Any) -> None:
    """The 6m normals of m particles whose words start at block first_block + 1 of the
    chunk's stream, into out (particle-major); raw (≥ 3m uint64) scratch."""
    _philox(k0, k1, chunk, first_block, (PER_PARTICLE * m + 7) // 8, raw)
    words = raw.view(np.uint32)  # the low half first on this (little-endian) machine
    for p in range(3 * m):
        out[2 * p], out[2 * p + 1] = _normal_pair(words[2 * p], words[2 * p + 1])


def _cos_sin_scalar(x: Any) -> Any:
    q = np.floor(x * _TWO_OVER_PI + F32(0.5))
    r = ((x - q * _PIO2[0]) - q * _PIO2[1]) - q * _PIO2[2]
    return _quarter_scalar(r, q - F32(4.0) * np.floor(q * F32(0.25)))


if numba is not None:
    def _jit(f: Callable[..., Any], **kw: Any) -> Any:
        return numba.njit(cache=True, nogil=True, error_model="numpy", **kw)(f)

    _philox = _jit(_philox_blocks)
    _quarter_scalar = _jit(_quarter_scalar, inline="always")
    _normal_pair = _jit(_normal_pair, inline="always")
    normals_block = _jit(_normals_block)
    cos_sin_scalar = _jit(_cos_sin_scalar, inline="always")

    @numba.njit(cache=True, nogil=True, error_model="numpy")
    def _chunk_normals(k0, k1, chunk, m, out):  # type: ignore[no-untyped-def]
        raw = np.empty(3 * SUB, np.uint64)
        for lo in range(0, m, SUB):
            s = min(SUB, m - lo)
            normals_block(k0, k1, chunk, lo * PER_PARTICLE // 8, s, raw,
                          out[PER_PARTICLE * lo:PER_PARTICLE * (lo + s)])

    @numba.njit(cache=True, nogil=True, error_model="numpy")
    def _box_muller_array(words, out):  # type: ignore[no-untyped-def]
        for p in range(words.size // 2):
            out[2 * p], out[2 * p + 1] = _normal_pair(words[2 * p], words[2 * p + 1])

    @numba.njit(cache=True, nogil=True, error_model="numpy")
    def _cos_sin_array(x, c, s):  # type: ignore[no-untyped-def]
        for i in range(x.size):
            c[i], s[i] = cos_sin_scalar(x[i])


def compiled_step_normals(key: np.ndarray, n: int) -> np.ndarray:
    """:func:`step_normals` by the compiled pass's own drawing code (for tests)."""
    out = np.empty(PER_PARTICLE * n, dtype=F32)
    k = np.asarray(key, dtype=np.uint64)
    for c, lo in enumerate(range(0, n, CHUNK)):
        m = min(CHUNK, n - lo)
        _chunk_normals(k[0], k[1], np.uint64(c), m, out[PER_PARTICLE * lo:PER_PARTICLE * (lo + m)])
    return np.ascontiguousarray(out.reshape(n, PER_PARTICLE).T)


def compiled_cos_sin(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`cos_sin` by the compiled pass's code (for tests)."""
    x = np.ascontiguousarray(x, dtype=F32)
    c, s = np.empty_like(x), np.empty_like(x)
    _cos_sin_array(x, c, s)
    return c, s


def compiled_box_muller(words: np.ndarray) -> np.ndarray:
    """:func:`box_muller` by the compiled pass's code (for tests)."""
    words = np.ascontiguousarray(words, dtype=U32)
    out = np.empty(words.size, dtype=F32)
    _box_muller_array(words, out)
    return out
