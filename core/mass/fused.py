"""One compiled pass per particle-filter step: propagate, kernel, weigh (numba).

The numpy step (``filter.py``) walks the 1M-particle arrays some forty times (each operation a
pass over memory); this pass reads each particle's ten states once and writes its ten new
states and its log-weight once. It computes what the numpy reference computes, operation by
operation in the same order and in float32, from the same standard normals: eq. 13–26 with
the thrust table read at the particle's altitude, airspeed and vertical rate (trilinear, as
``performance.interpolate_table``), eq. 18–19, the kernel of eq. 40 (paper or Liu–West, whose
moments the caller takes beforehand), eq. 27's bounds and eq. 39. The normals are drawn in
the pass, ``normals.SUB`` particles at a time, from the chunk's Philox stream
(``core.mass.normals``, whose arithmetic ln, cos and sin the numpy step uses too); the density's
power is numpy's own, computed before the pass. So the pass gives the numpy step's results
bit for bit (``tests/core/mass/test_fused.py``), and a seeded run the same estimates on either
path.
Resampling and the gather after it are compiled in ``core.mass.fused_resample``.

It also sums the prior's predicted observation E[h(x_t)] under the previous weights (eq. 8,
float64 sums), which the numpy step computes in eight more passes.

From two chunks of ``CHUNK`` particles the pass runs on numba's threads, chunk by chunk; each
chunk's sums are kept apart and added in chunk order, so the run does not depend on the number
of threads (``NUMBA_NUM_THREADS``).

numba is optional: :data:`AVAILABLE` is False without it and the filter runs the numpy path.
The compiled code is cached on disk (``cache=True``): the first run on a machine compiles for
some seconds, later processes load it.
"""

from __future__ import annotations

import os
import threading

import numpy as np

from core.mass.dynamics import STATE_FIELDS, ARParams, Conditions, PointMassState
from core.mass.normals import CHUNK, PER_PARTICLE, SUB
from core.mass.performance import (
    _BREAK_INDEX,
    ALT_STEP_FT,
    ROC_STEP_FPM,
    TAS_MIN_KT,
    TAS_STEP_KT,
    DragPolar,
    Performance,
    air_density,
)
from core.units import FPM, FT, G0, KT

try:  # optional: the numpy path is the reference and the fallback
    import numba
except ImportError:  # pragma: no cover - depends on the installation
    numba = None  # type: ignore[assignment]

AVAILABLE = numba is not None
F32 = np.float32
# numba's threads run one parallel call at a time (the workqueue layer, the one every
# installation has, aborts on concurrent calls; the app runs filters in threads). A layer
# that survives fork() (not GNU OpenMP): worker processes forked from a process that ran a
# filter run filters too. NUMBA_THREADING_LAYER and NUMBA_NUM_THREADS set by the user win.
PARALLEL_LOCK = threading.Lock()
if AVAILABLE and "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "forksafe"  # type: ignore[attr-defined]


def _pass_range(chunk, lo, hi, key, state, rho_, out, logw, prev_w, table, consts,  # type: ignore[no-untyped-def]
                kern, y, ys, scale, use):
    """The loop over the particles lo..hi−1 of chunk ``chunk`` (compiled by numba when
    available): Σ w_prev h(x) there (float64, eight sums). Arrays float32 unless named
    otherwise.

    key (2,) uint64: the step's Philox key (``core.mass.normals``), whose normals (v_z, w_x,
    w_y, kernel m, kernel η, ψ) are drawn here, ``normals.SUB`` particles at a time; state,
    out: tuples of the ten state arrays (n,); rho_: density at the state's altitude; logw
    (n,); prev_w (n,) float64, or (0,) for 1/n; table (alt, tas, roc) thrust (N); consts,
    kern: scalars (see ``propagate_weigh``); y, ys, scale (8,): the observation relative to
    the origin, y·scale and √(½/σ²); use (8,) bool: observed.
    """
    m_, e_, x_, y_, z_, vax_, vay_, vz_, vwx_, vwy_ = state
    m_o, e_o, x_o, y_o, z_o, vax_o, vay_o, vz_o, vwx_o, vwy_o = out
    n = m_.size
    (dt, half_s, cd0, k, a_vz, s_vz, a_wx, s_wx, a_wy, s_wy, oew, mtow,
     low_widen, high, eta_slope, sigma_psi) = consts
    c_m, a_m, l00, c_e, a_e, l10, l11 = kern
    n_alt, n_tas, n_roc = table.shape
    lim_z, lim_v, lim_r = F32(n_alt - 1.0001), F32(n_tas - 1.0001), F32(n_roc - 1.0001)
    inv_alt, inv_tas, inv_roc = F32(1.0 / (ALT_STEP_FT * FT)), F32(1.0 / (TAS_STEP_KT * KT)), \
        F32(1.0 / (ROC_STEP_FPM * FPM))
    v0, brk = F32(TAS_MIN_KT * KT), F32(_BREAK_INDEX)
    g0, one, zero = F32(G0), F32(1.0), F32(0.0)
    span = F32(float(mtow) - float(oew))
    equal = prev_w.size == 0
    inv_n = 1.0 / n
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    raw = np.empty(3 * SUB, np.uint64)
    eps = np.empty(PER_PARTICLE * SUB, np.float32)
    for sub in range(lo, hi, SUB):
        normals_block(key[0], key[1], np.uint64(chunk), (sub - lo) * PER_PARTICLE // 8,
                      min(SUB, hi - sub), raw, eps)
        for i in range(sub, min(sub + SUB, hi)):
            e6 = PER_PARTICLE * (i - sub)
            m, eta, x, yy, z = m_[i], e_[i], x_[i], y_[i], z_[i]
            vax, vay, vz, vwx, vwy = vax_[i], vay_[i], vz_[i], vwx_[i], vwy_[i]
            # eq. 20–26: acceleration at the state of t−1
            va2 = vax * vax + vay * vay
            v2 = vz * vz + va2
            rho = rho_[i]
            qs = rho * half_s * v2
            v = np.sqrt(v2)
            # thrust table at (z, v, |v_z|): performance.grid_coordinates + interpolate_table
            fz = z * inv_alt
            if fz > brk:
                fz += one
            fv = (v - v0) * inv_tas
            fr = abs(vz) * inv_roc
            fz = min(max(fz, zero), lim_z)
            fv = min(max(fv, zero), lim_v)
            fr = min(max(fr, zero), lim_r)
            iz, iv, ir = int(fz), int(fv), int(fr)
            fz -= F32(iz)  # float32, as numpy's in-place arithmetic (an int would promote)
            fv -= F32(iv)
            fr -= F32(ir)
            c00 = table[iz, iv, ir] + (table[iz, iv, ir + 1] - table[iz, iv, ir]) * fr
            c01 = table[iz, iv + 1, ir] + (table[iz, iv + 1, ir + 1] - table[iz, iv + 1, ir]) * fr
            c10 = table[iz + 1, iv, ir] + (table[iz + 1, iv, ir + 1] - table[iz + 1, iv, ir]) * fr
            c11 = table[iz + 1, iv + 1, ir] + (table[iz + 1, iv + 1, ir + 1]
                                               - table[iz + 1, iv + 1, ir]) * fr
            c00 += (c01 - c00) * fv
            c10 += (c11 - c10) * fv
            thrust = (c00 + (c10 - c00) * fz) * eta
            lift = m * g0
            drag = qs * cd0 + lift * lift * k / qs
            acc = ((thrust - drag) / m - vz / v * g0) / np.sqrt(va2)
            # eq. 15–17, then eq. 18–19 on v_z and the wind of t−1
            x1 = x + (vax + vwx) * dt
            y1 = yy + (vay + vwy) * dt
            z1 = z + vz * dt
            vax1 = vax + acc * vax * dt
            vay1 = vay + acc * vay * dt
            vz1 = vz * a_vz + s_vz * eps[e6]
            vwx1 = vwx * a_wx + s_wx * eps[e6 + 1]
            vwy1 = vwy * a_wy + s_wy * eps[e6 + 2]
            # eq. 40, lines 21–28: kernel on m and η, bounds of eq. 27, heading rotated by dψ
            z0 = eps[e6 + 3]
            m1 = (m - c_m) * a_m + c_m + z0 * l00
            m1 = min(max(m1, oew), mtow)
            e1 = (eta - c_e) * a_e + c_e + z0 * l10 + eps[e6 + 4] * l11
            low = (one - eta_slope * (mtow - m1) / span) * low_widen
            e1 = min(max(e1, low), high)
            c, s = cos_sin_scalar(eps[e6 + 5] * sigma_psi)
            vax2 = vax1 * c + vay1 * s
            vay2 = vay1 * c - vax1 * s
            m_o[i], e_o[i], x_o[i], y_o[i], z_o[i] = m1, e1, x1, y1, z1
            vax_o[i], vay_o[i], vz_o[i], vwx_o[i], vwy_o[i] = vax2, vay2, vz1, vwx1, vwy1
            # eq. 39 with diagonal Σ: −Σ_j ((h_j − y_j) √(½/σ_j²))², observed j only
            lw = zero
            if use[0]:
                r = x1 * scale[0] - ys[0]
                lw -= r * r
            if use[1]:
                r = y1 * scale[1] - ys[1]
                lw -= r * r
            if use[2]:
                r = z1 * scale[2] - ys[2]
                lw -= r * r
            if use[3]:
                r = (vax2 + vwx1 - y[3]) * scale[3]
                lw -= r * r
            if use[4]:
                r = (vay2 + vwy1 - y[4]) * scale[4]
                lw -= r * r
            if use[5]:
                r = vz1 * scale[5] - ys[5]
                lw -= r * r
            if use[6]:
                r = vwx1 * scale[6] - ys[6]
                lw -= r * r
            if use[7]:
                r = vwy1 * scale[7] - ys[7]
                lw -= r * r
            logw[i] = lw
            w = inv_n if equal else prev_w[i]
            s0 += w * x1
            s1 += w * y1
            s2 += w * z1
            s3 += w * vax2
            s4 += w * vay2
            s5 += w * vz1
            s6 += w * vwx1
            s7 += w * vwy1
    return s0, s1, s2, s3, s4, s5, s6, s7


if AVAILABLE:
    from core.mass.normals import cos_sin_scalar, normals_block

    _range = numba.njit(cache=True, nogil=True, error_model="numpy")(_pass_range)

    @numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
    def _chunks(key, state, rho_, out, logw, partial, prev_w, table, consts,  # type: ignore[no-untyped-def]
                kern, y, ys, scale, use):
        """:func:`_pass_range` over the chunks of ``CHUNK`` particles, on numba's threads;
        partial (chunks, 8): each chunk's sums, added up in chunk order by the caller."""
        n = state[0].size
        for c in numba.prange(partial.shape[0]):
            lo = c * CHUNK
            sums = _range(c, lo, min(lo + CHUNK, n), key, state, rho_, out, logw, prev_w, table,
                          consts, kern, y, ys, scale, use)
            for j in range(8):
                partial[c, j] = sums[j]


def threads() -> int:
    """The threads a compiled step uses: numba's (``NUMBA_NUM_THREADS``; 1 without numba)."""
    return int(numba.get_num_threads()) if AVAILABLE else 1


def kernel_coefficients(kernel: str, kernel_m: float, kernel_eta: float,
                        liu_west: tuple[float, float, float, np.ndarray] | None
                        ) -> tuple[float, ...]:
    """(c_m, a_m, l00, c_e, a_e, l10, l11): m' = (m − c_m) a_m + c_m + l00 z0, η' likewise
    + l10 z0 + l11 z1. Paper: a random walk; Liu–West: (a, θ̄_m, θ̄_η, L) from the caller."""
    if kernel == "paper":
        return 0.0, 1.0, kernel_m, 0.0, 1.0, 0.0, kernel_eta
    a, mu_m, mu_e, L = liu_west  # type: ignore[misc]
    return mu_m, a, L[0, 0], mu_e, a, L[1, 0], L[1, 1]


def propagate_weigh(p: PointMassState, perf: Performance, ar: ARParams, dt: float,
                    cond: Conditions, key: np.ndarray, kern: tuple[float, ...],
                    eta_bounds: tuple[float, float, float], sigma_psi_rad: float,
                    y: np.ndarray,
                    var: np.ndarray, prev_w: np.ndarray | None
                    ) -> tuple[PointMassState, np.ndarray, np.ndarray]:
    """The compiled pass: (prior after the kernel, log p(y_t | x_t) float32, E_prev[h(x_t)]).

    ``key``: the step's Philox key, whose normals (``normals.step_normals``) the pass draws
    chunk by chunk; ``kern`` from
    :func:`kernel_coefficients`; ``eta_bounds``: (factor, upper bound, slope s): the lower
    bound is factor · (1 − s (m_max − m)/(m_max − m_min)), eq. 27 at s = 0.2 as widened by the
    thrust-model error, a constant at s = 0 (the derated take-off); ``y`` relative to the
    origin, NaN where not observed.
    """
    if not AVAILABLE:
        raise RuntimeError("numba is not installed: use the numpy step")
    n = len(p)
    state = tuple(np.ascontiguousarray(getattr(p, f), dtype=F32) for f in STATE_FIELDS)
    out = tuple(np.empty(n, dtype=F32) for _ in STATE_FIELDS)
    logw = np.empty(n, dtype=F32)
    polar = cond.polar or DragPolar(perf.cd0, perf.k)
    table = (perf.takeoff_table if cond.takeoff else perf.climb_table).slice_dT(cond.dT_k, F32)
    root = np.sqrt(dt)
    consts = tuple(F32(c) for c in (
        dt, 0.5 * perf.wing_area_m2, polar.cd0, polar.k,
        ar.alpha_vz ** dt, ar.sigma_vz * root, ar.alpha_wx ** dt, ar.sigma_wx * root,
        ar.alpha_wy ** dt, ar.sigma_wy * root, perf.oew_kg, perf.mtow_kg, eta_bounds[0],
        eta_bounds[1], eta_bounds[2], sigma_psi_rad))
    use = np.isfinite(y)
    scale = np.sqrt(0.5 / var).astype(F32)
    y0 = np.where(use, y, 0.0)
    ys = np.array([F32(y0[j] * scale[j]) for j in range(8)], dtype=F32)  # as log_likelihood
    rho = air_density(state[4], cond.dT_k)  # the numpy step's own density: identical bits
    partial = np.empty((-(-n // CHUNK), 8))
    args = (np.asarray(key, dtype=np.uint64), state, rho, out, logw,
            np.empty(0) if prev_w is None else np.asarray(prev_w, dtype=np.float64),
            np.ascontiguousarray(table, dtype=F32), consts, tuple(F32(c) for c in kern),
            y0.astype(F32), ys, scale, use)
    if partial.shape[0] == 1:  # one chunk: no threads to start
        partial[0] = _range(0, 0, n, *args)
    else:
        with PARALLEL_LOCK:
            _chunks(*args[:5], partial, *args[5:])
    s = partial.sum(axis=0)  # chunk by chunk, in order
    pred = np.array([s[0], s[1], s[2], s[3] + s[6], s[4] + s[7], s[5], s[6], s[7]])
    return PointMassState(*out), logw, pred
