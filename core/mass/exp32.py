"""exp in float32 arithmetic: the same bits in numpy and in compiled code, on every CPU.

exp x = 2^k e^r with k = ⌊x log₂e + ½⌋ and r = x − k ln 2 (ln 2 in two parts, the first exact
times any k here, so |r| ≤ 0.35), e^r by its Taylor series to r⁷, and 2^k built from its
bits. Only +, −, × and exact bit operations: numpy's SIMD exp and the C library's ``expf``
differ in the last bit between functions and CPUs; this does not. Within 2 float32 ulps of
exp over [−87, 88] (``tests/core/mass/test_exp32.py``).

:func:`exp_reduced` and, compiled, :func:`exp_reduced_scalar` give (e^r, k) for callers that
fold 2^k into a product of their own (``core.mass.density32``); :func:`exp32` is the whole exp,
0 below ``EXP_MIN`` (e⁻⁸⁷ ≈ 1.6·10⁻³⁸, where float32 has no more normal numbers).
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:  # optional: the numpy functions are the reference
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None  # type: ignore[assignment]

F32 = np.float32
EXP_MIN = F32(-87.0)
TAYLOR = tuple(F32(1.0 / float(np.prod(np.arange(1, k + 1)))) for k in range(8))  # 1/k!
LOG2E = F32(1.0 / np.log(2.0))
LN2_HI, LN2_LO = F32(0.693359375), F32(-2.12194440e-4)


def horner(z: np.ndarray, coef: tuple[np.float32, ...]) -> np.ndarray:
    """coef[0] + z (coef[1] + z (…)), Horner, in float32 (the numpy side of the series here,
    in ``core.mass.density32`` and in ``core.mass.normals``)."""
    out = np.full_like(z, coef[-1])
    for c in coef[-2::-1]:
        out *= z
        out += c
    return out


def exp_reduced(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(e^r, k) of exp x = 2^k e^r for float32 x (module docstring); k float32 integers."""
    x = np.asarray(x, dtype=F32)
    k = np.floor(x * LOG2E + F32(0.5))
    r = (x - k * LN2_HI) - k * LN2_LO
    return horner(r, TAYLOR), k


def pow2(k: np.ndarray) -> np.ndarray:
    """2^k (float32) for float32 integers −126 ≤ k ≤ 127, from its bits."""
    return ((k.astype(np.int32) + np.int32(127)) << np.int32(23)).view(F32)


def exp32(x: np.ndarray) -> np.ndarray:
    """exp x in float32 for x ≤ 88; 0 below ``EXP_MIN``."""
    x = np.asarray(x, dtype=F32)
    low = x < EXP_MIN
    p, k = exp_reduced(np.where(low, F32(0.0), x))
    out = p * pow2(k)
    out[low] = F32(0.0)
    return out


def _exp_reduced_scalar(x: Any) -> Any:
    """:func:`exp_reduced` of one float32, operation for operation: (e^r, the bits of 2^k as
    uint32, for a float32 view in a loop of the caller's own, which keeps it on SIMD lanes)."""
    k = np.floor(x * LOG2E + F32(0.5))
    r = (x - k * LN2_HI) - k * LN2_LO
    p = TAYLOR[7]
    for c in TAYLOR[6::-1]:  # unrolled by LLVM
        p = p * r + c
    return p, np.uint32((np.int32(k) + np.int32(127)) << np.int32(23))


if numba is not None:
    exp_reduced_scalar = numba.njit(cache=True, nogil=True, error_model="numpy",
                                    inline="always")(_exp_reduced_scalar)

    @numba.njit(cache=True, nogil=True, error_model="numpy")
    def _exp_array(x, scaled, bits, out):  # type: ignore[no-untyped-def]
        for i in range(x.size):
            scaled[i], bits[i] = exp_reduced_scalar(x[i])
        two_k = bits.view(np.float32)
        for i in range(x.size):
            out[i] = scaled[i] * two_k[i]


def compiled_exp(x: np.ndarray) -> np.ndarray:
    """e^r · 2^k by :func:`exp_reduced_scalar`, the compiled code (for tests; x in [−87, 88])."""
    x = np.ascontiguousarray(x, dtype=F32)
    out, scaled = np.empty_like(x), np.empty_like(x)
    _exp_array(x, scaled, np.empty(x.size, np.uint32), out)
    return out
