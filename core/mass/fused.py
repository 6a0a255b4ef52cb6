"""One compiled pass per particle-filter step: propagate, kernel, weigh (numba).

The numpy step (``filter.py``) walks the 1M-particle arrays some forty times (each operation a
pass over memory); this pass reads each particle's ten states once and writes its ten new
states and its log-weight once. It computes what the numpy reference computes, operation by
operation in the same order and in float32, from the same standard normals: eq. 13–26 with
the thrust table read at the particle's altitude, airspeed and vertical rate (trilinear, as
``performance.interpolate_table``), eq. 18–19, the kernel of eq. 40 (paper or Liu–West, whose
moments the caller takes beforehand), eq. 27's bounds and eq. 39. The normals are drawn in
the pass, ``normals.SUB`` particles at a time, from the chunk's Philox stream
(``core.mass.normals``, whose arithmetic ln, cos and sin the numpy step uses too), and the
density is ``core.mass.density32``'s arithmetic, as in the numpy step. So the pass gives the
numpy step's results bit for bit (``tests/core/mass/test_fused.py``), and a seeded run the
same estimates on either path.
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


def _pass_range(chunk, lo, hi, key, state, dT, out, logw, prev_w, table, consts,  # type: ignore[no-untyped-def]
                kern, y, ys, scale, use, every, sample):
    """The particles lo..hi−1 of chunk ``chunk`` (compiled by numba when available): Σ w_prev
    h(x) there (float64, eight sums). Arrays float32 unless named otherwise.

    key (2,) uint64: the step's Philox key (``core.mass.normals``), whose normals (v_z, w_x,
    w_y, kernel m, kernel η, ψ) are drawn here; state, out: tuples of the ten state arrays
    (n,); dT: the temperature deviation (K) of the density; logw (n,); prev_w (n,) float64,
    or (0,) for 1/n; table (alt, tas, roc) thrust (N); consts, kern: scalars (see
    ``propagate_weigh``); y, ys, scale (8,): the observation relative to the origin, y·scale
    and √(½/σ²); use (8,) bool: observed; every, sample: the new states of every ``every``-th
    particle (0, 1·every, …) into the ten arrays ``sample`` (every = 0: none).

    ``normals.SUB`` particles at a time, in cache: the normals, the density
    (``core.mass.density32``), then each equation as its own loop over those particles, each
    loop reading and writing few enough arrays for the compiler to run it on SIMD lanes (one
    loop over everything stayed scalar), the thrust table's reads in a loop of their own
    (which stays scalar), then the sums, in particle order.
    """
    m_, e_, x_, y_, z_, vax_, vay_, vz_, vwx_, vwy_ = state
    m_o, e_o, x_o, y_o, z_o, vax_o, vay_o, vz_o, vwx_o, vwy_o = out
    n = m_.size
    (dt, half_s, cd0, k, a_vz, s_vz, a_wx, s_wx, a_wy, s_wy, oew, mtow,
     low_widen, high, eta_slope, sigma_psi) = consts
    c_m, a_m, l00, c_e, a_e, l10, l11 = kern
    u0, u1, u2, u3, u4, u5, u6, u7 = use[0], use[1], use[2], use[3], use[4], use[5], use[6], \
        use[7]
    q0, q1, q2, q3, q4, q5, q6, q7 = scale[0], scale[1], scale[2], scale[3], scale[4], \
        scale[5], scale[6], scale[7]
    p0, p1, p2, p5, p6, p7 = ys[0], ys[1], ys[2], ys[5], ys[6], ys[7]
    y3, y4 = y[3], y[4]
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
    acc = np.empty(SUB, np.float32)
    thrust = np.empty(SUB, np.float32)
    frac_z = np.empty(SUB, np.float32)
    frac_v = np.empty(SUB, np.float32)
    frac_r = np.empty(SUB, np.float32)
    cell = np.empty(SUB, np.int32)
    flat = table.ravel()
    n_tas32, n_roc32, plane = np.int32(n_tas), np.int32(n_roc), n_tas * n_roc
    va1 = np.empty(SUB, np.float32)
    vb1 = np.empty(SUB, np.float32)
    rho = np.empty(SUB, np.float32)
    rho_scaled = np.empty(SUB, np.float32)
    rho_bits = np.empty(SUB, np.uint32)
    for sub in range(lo, hi, SUB):
        mm = min(SUB, hi - sub)
        normals_block(key[0], key[1], np.uint64(chunk), (sub - lo) * PER_PARTICLE // 8, mm,
                      raw, eps)
        top = sub + mm  # views of this sub-block: indices from 0, which numba knows are ≥ 0
        m, e, x, yy, z = m_[sub:top], e_[sub:top], x_[sub:top], y_[sub:top], z_[sub:top]
        vax, vay, vz = vax_[sub:top], vay_[sub:top], vz_[sub:top]
        vwx, vwy = vwx_[sub:top], vwy_[sub:top]
        m1, e1, x1, y1, z1 = m_o[sub:top], e_o[sub:top], x_o[sub:top], y_o[sub:top], z_o[sub:top]
        vax2, vay2, vz1 = vax_o[sub:top], vay_o[sub:top], vz_o[sub:top]
        vwx1, vwy1, lw = vwx_o[sub:top], vwy_o[sub:top], logw[sub:top]
        density_block(z, dT, rho_scaled, rho_bits, rho)  # density32.particle_density
        for j in range(mm):  # the thrust table's cell at (z, v, |v_z|): grid_coordinates
            v = np.sqrt(vz[j] * vz[j] + (vax[j] * vax[j] + vay[j] * vay[j]))
            fz = z[j] * inv_alt
            if fz > brk:
                fz += one
            fv = (v - v0) * inv_tas
            fr = abs(vz[j]) * inv_roc
            fz = min(max(fz, zero), lim_z)
            fv = min(max(fv, zero), lim_v)
            fr = min(max(fr, zero), lim_r)
            iz, iv, ir = np.int32(fz), np.int32(fv), np.int32(fr)
            frac_z[j] = fz - F32(iz)  # float32, as numpy's in-place arithmetic
            frac_v[j] = fv - F32(iv)
            frac_r[j] = fr - F32(ir)
            cell[j] = (iz * n_tas32 + iv) * n_roc32 + ir
        for j in range(mm):  # trilinear in that cell (interpolate_table): table reads, scalar
            b, fr, fv = cell[j], frac_r[j], frac_v[j]
            c00 = flat[b] + (flat[b + 1] - flat[b]) * fr
            c01 = flat[b + n_roc] + (flat[b + n_roc + 1] - flat[b + n_roc]) * fr
            b += plane
            c10 = flat[b] + (flat[b + 1] - flat[b]) * fr
            c11 = flat[b + n_roc] + (flat[b + n_roc + 1] - flat[b + n_roc]) * fr
            c00 += (c01 - c00) * fv
            c10 += (c11 - c10) * fv
            thrust[j] = (c00 + (c10 - c00) * frac_z[j]) * e[j]
        for j in range(mm):  # eq. 20–26: acceleration at the state of t−1
            va2 = vax[j] * vax[j] + vay[j] * vay[j]
            v2 = vz[j] * vz[j] + va2
            qs = rho[j] * half_s * v2
            lift = m[j] * g0
            drag = qs * cd0 + lift * lift * k / qs
            acc[j] = ((thrust[j] - drag) / m[j] - vz[j] / np.sqrt(v2) * g0) / np.sqrt(va2)
        for j in range(mm):  # eq. 15–17
            x1[j] = x[j] + (vax[j] + vwx[j]) * dt
            y1[j] = yy[j] + (vay[j] + vwy[j]) * dt
            z1[j] = z[j] + vz[j] * dt
        for j in range(mm):
            va1[j] = vax[j] + acc[j] * vax[j] * dt
            vb1[j] = vay[j] + acc[j] * vay[j] * dt
        for j in range(mm):  # eq. 18–19 on v_z and the wind of t−1
            vz1[j] = vz[j] * a_vz + s_vz * eps[PER_PARTICLE * j]
            vwx1[j] = vwx[j] * a_wx + s_wx * eps[PER_PARTICLE * j + 1]
            vwy1[j] = vwy[j] * a_wy + s_wy * eps[PER_PARTICLE * j + 2]
        for j in range(mm):  # eq. 40, lines 21–28: kernel on m and η, bounds of eq. 27
            z0 = eps[PER_PARTICLE * j + 3]
            mk = (m[j] - c_m) * a_m + c_m + z0 * l00
            mk = min(max(mk, oew), mtow)
            ek = (e[j] - c_e) * a_e + c_e + z0 * l10 + eps[PER_PARTICLE * j + 4] * l11
            low = (one - eta_slope * (mtow - mk) / span) * low_widen
            m1[j] = mk
            e1[j] = min(max(ek, low), high)
        for j in range(mm):  # line 27–28: the airspeed rotated by the heading kernel's dψ
            c, s = cos_sin_scalar(eps[PER_PARTICLE * j + 5] * sigma_psi)
            vax2[j] = va1[j] * c + vb1[j] * s
            vay2[j] = vb1[j] * c - va1[j] * s
        if every > 0:  # the display subsample, from the cache
            for i in range(-(-sub // every) * every, top, every):
                j, r = i - sub, i // every
                sample[0][r], sample[1][r], sample[2][r], sample[3][r] = m1[j], e1[j], x1[j], y1[j]
                sample[4][r], sample[5][r], sample[6][r] = z1[j], vax2[j], vay2[j]
                sample[7][r], sample[8][r], sample[9][r] = vz1[j], vwx1[j], vwy1[j]
        for j in range(mm):
            # eq. 39 with diagonal Σ: −Σ_j ((h_j − y_j) √(½/σ_j²))², observed j only
            lwj = zero
            if u0:
                r = x1[j] * q0 - p0
                lwj -= r * r
            if u1:
                r = y1[j] * q1 - p1
                lwj -= r * r
            if u2:
                r = z1[j] * q2 - p2
                lwj -= r * r
            if u3:
                r = (vax2[j] + vwx1[j] - y3) * q3
                lwj -= r * r
            if u4:
                r = (vay2[j] + vwy1[j] - y4) * q4
                lwj -= r * r
            if u5:
                r = vz1[j] * q5 - p5
                lwj -= r * r
            if u6:
                r = vwx1[j] * q6 - p6
                lwj -= r * r
            if u7:
                r = vwy1[j] * q7 - p7
                lwj -= r * r
            lw[j] = lwj
        for j in range(mm):  # E_prev[h(x_t)], in particle order
            w = inv_n if equal else prev_w[sub + j]
            s0 += w * x1[j]
            s1 += w * y1[j]
            s2 += w * z1[j]
            s3 += w * vax2[j]
            s4 += w * vay2[j]
            s5 += w * vz1[j]
            s6 += w * vwx1[j]
            s7 += w * vwy1[j]
    return s0, s1, s2, s3, s4, s5, s6, s7


if AVAILABLE:
    from core.mass.density32 import density_block
    from core.mass.normals import cos_sin_scalar, normals_block

    _range = numba.njit(cache=True, nogil=True, error_model="numpy")(_pass_range)

    @numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
    def _chunks(key, state, dT, out, logw, partial, prev_w, table, consts,  # type: ignore[no-untyped-def]
                kern, y, ys, scale, use, every, sample):
        """:func:`_pass_range` over the chunks of ``CHUNK`` particles, on numba's threads;
        partial (chunks, 8): each chunk's sums, added up in chunk order by the caller."""
        n = logw.size
        for c in numba.prange(partial.shape[0]):
            lo = c * CHUNK
            sums = _range(c, lo, min(lo + CHUNK, n), key, state, dT, out, logw, prev_w,
                          table, consts, kern, y, ys, scale, use, every, sample)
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
                    y: np.ndarray, var: np.ndarray, prev_w: np.ndarray | None,
                    every: int = 0
                    ) -> tuple[PointMassState, np.ndarray, np.ndarray, PointMassState | None]:
    """The compiled pass: (prior after the kernel, log p(y_t | x_t) float32, E_prev[h(x_t)],
    the prior's particles 0, every, 2·every, … for the display, or None at every = 0).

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
    partial = np.empty((-(-n // CHUNK), 8))
    sample = tuple(np.empty(-(-n // every) if every > 0 else 0, dtype=F32) for _ in STATE_FIELDS)
    args = (np.asarray(key, dtype=np.uint64), state, F32(cond.dT_k), out, logw,
            np.empty(0) if prev_w is None else np.asarray(prev_w, dtype=np.float64),
            np.ascontiguousarray(table, dtype=F32), consts, tuple(F32(c) for c in kern),
            y0.astype(F32), ys, scale, use, np.int64(every), sample)
    if partial.shape[0] == 1:  # one chunk: no threads to start
        partial[0] = _range(0, 0, n, *args)
    else:
        with PARALLEL_LOCK:
            _chunks(*args[:5], partial, *args[5:])
    s = partial.sum(axis=0)  # chunk by chunk, in order
    pred = np.array([s[0], s[1], s[2], s[3] + s[6], s[4] + s[7], s[5], s[6], s[7]])
    return PointMassState(*out), logw, pred, PointMassState(*sample) if every > 0 else None
