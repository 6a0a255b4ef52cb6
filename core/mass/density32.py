"""The particles' air density in float32 arithmetic, the same bits in numpy and in the pass.

ρ = ρ₀ θ^b · T_ISA / (T_ISA + dT), θ = 1 − L z / T₀ (z at most the tropopause), b = g/(R L) − 1,
and above the tropopause × exp(−g (z − 11 km)/(R T₁₁)): ``atmosphere.air_density``, with
the power written as exp(b ln θ):

- ln θ = 2 atanh s, s = (θ − 1)/(θ + 1), by its series to s¹¹ (|s| ≤ 0.142 for the clamped
  altitudes below);
- exp x = 2^k e^r by ``core.mass.exp32``.

Only +, −, ×, ÷ and exact bit operations, so the compiled pass (``core.mass.fused``) and the
numpy step give the same bits, where numpy's SIMD power and the C library's ``powf`` differ in
the last bit. Within 6·10⁻⁷ of the float64 density over the whole clamped range (numpy's
float32 power: 5·10⁻⁷; ``tests/core/mass/test_density32.py``). Altitudes are clamped to
``Z_MIN_M`` … ``Z_MAX_M``: a particle outside has the density at the edge (below −5 km no
airfield; from 20 km the ISA's next layer, which ``air_density`` does not model either).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from core.mass.atmosphere import H_TROPO, LAPSE, R_AIR, RHO0, T0_ISA, T_TROPO
from core.mass.exp32 import exp_reduced, horner, pow2
from core.units import G0

try:  # optional: the numpy function is the reference
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None  # type: ignore[assignment]

F32 = np.float32
Z_MIN_M, Z_MAX_M = -5000.0, 20000.0  # m (module docstring)

_ZMIN, _ZMAX, _HT = F32(Z_MIN_M), F32(Z_MAX_M), F32(H_TROPO)
_SLOPE = F32(-LAPSE / T0_ISA)  # θ = 1 + z · slope
_POWER = F32(G0 / (R_AIR * LAPSE) - 1.0)  # b
_STRATO = F32(-G0 / (R_AIR * T_TROPO))  # per metre above the tropopause
_NEG_LAPSE, _T0, _RHO0 = F32(-LAPSE), F32(T0_ISA), F32(RHO0)
_ATANH = tuple(F32(2.0 / (2 * k + 1)) for k in range(6))  # 2, 2/3, …, 2/11


def particle_density(z_m: np.ndarray, dT_k: float) -> np.ndarray:
    """ρ (kg/m³, float32) at pressure altitudes ``z_m`` with the temperature ISA + ``dT_k``."""
    z = np.clip(np.asarray(z_m, dtype=F32), _ZMIN, _ZMAX)
    zt = np.minimum(z, _HT)
    theta = F32(1.0) + zt * _SLOPE
    s = (theta - F32(1.0)) / (theta + F32(1.0))
    x = (horner(s * s, _ATANH) * s) * _POWER + np.maximum(z - _HT, F32(0.0)) * _STRATO
    e_r, k = exp_reduced(x)
    t_isa = zt * _NEG_LAPSE + _T0
    return ((e_r * _RHO0) * (t_isa / (t_isa + F32(dT_k)))) * pow2(k)


def _density_scaled(z: Any, dT: Any) -> Any:
    """:func:`particle_density` of one altitude, operation for operation, less its last
    product: (ρ / 2^k, the bits of 2^k as uint32), which the caller multiplies in a loop of its
    own (a float32 view of the bits), so that the loops run on SIMD lanes."""
    z = min(max(z, _ZMIN), _ZMAX)
    zt = min(z, _HT)
    theta = F32(1.0) + zt * _SLOPE
    s = (theta - F32(1.0)) / (theta + F32(1.0))
    q = s * s
    pl = _ATANH[5]
    for c in _ATANH[4::-1]:  # unrolled by LLVM
        pl = pl * q + c
    x = (pl * s) * _POWER + max(z - _HT, F32(0.0)) * _STRATO
    e_r, bits = exp_reduced_scalar(x)
    t_isa = zt * _NEG_LAPSE + _T0
    return (e_r * _RHO0) * (t_isa / (t_isa + dT)), bits


def _density_block(z: Any, dT: Any, scaled: Any, bits: Any, out: Any) -> None:
    """out[j] = the density at z[j] for j < z.size; scaled (float32) and bits (uint32),
    scratch at least as long. The compiled pass calls it for each of its sub-blocks, and
    :func:`compiled_density` for the tests."""
    for j in range(z.size):
        scaled[j], bits[j] = density_scaled(z[j], dT)
    two_k = bits.view(np.float32)
    for j in range(z.size):
        out[j] = scaled[j] * two_k[j]


if numba is not None:
    from core.mass.exp32 import exp_reduced_scalar

    density_scaled = numba.njit(cache=True, nogil=True, error_model="numpy",
                                inline="always")(_density_scaled)
    density_block = numba.njit(cache=True, nogil=True, error_model="numpy")(_density_block)


def compiled_density(z_m: np.ndarray, dT_k: float) -> np.ndarray:
    """:func:`particle_density` by the compiled pass's code (for tests)."""
    z = np.ascontiguousarray(z_m, dtype=F32)
    out, scaled = np.empty_like(z), np.empty_like(z)
    density_block(z, F32(dT_k), scaled, np.empty(z.size, np.uint32), out)
    return out
