"""Random draws of the particle filter and the Liu–West kernel on (m, η).

:func:`gaussian` gives the initial cloud's standard normals (Box–Muller from float32 uniforms,
3× faster than numpy's float32 normal here; tails cut at ±5.8 σ); each step's come from
``core.mass.normals``. :func:`liu_west` is the shrinkage kernel of Liu & West (2001), a
documented deviation from eq. 40 explained in ``core.mass.filter``.
"""

from __future__ import annotations

import numpy as np

from core.mass.dynamics import PointMassState
from core.mass.params import DTYPE, FilterParams


def gaussian(rng: np.random.Generator, n: int) -> np.ndarray:
    """n standard normal float32 draws by Box–Muller from float32 uniforms."""
    half = (n + 1) // 2
    u = rng.random(2 * half, dtype=DTYPE)
    r, theta = u[:half], u[half:]
    np.subtract(DTYPE(1.0), r, out=r)  # in (0, 1]
    np.log(r, out=r)
    r *= DTYPE(-2.0)
    np.sqrt(r, out=r)
    theta *= DTYPE(2.0 * np.pi)
    out = np.empty(2 * half, dtype=DTYPE)
    np.cos(theta, out=out[:half])
    np.sin(theta, out=out[half:])
    out[:half] *= r
    out[half:] *= r
    return out[:n]


def liu_west_moments(mass: np.ndarray, eta: np.ndarray, params: FilterParams,
                     w: np.ndarray | None
                     ) -> tuple[float, float, float, np.ndarray, np.ndarray, np.ndarray]:
    """a, θ̄_m, θ̄_η, the Cholesky factor L of h² V, and the centred m − θ̄_m, η − θ̄_η, of the
    cloud's masses and thrust settings.

    The Liu–West step's moments, shared by :func:`liu_west` and the compiled step
    (``core.mass.fused``). Moments in float32 on centred values (mass σ ~ 10³ kg against a
    mean ~ 10⁴–10⁵ kg).
    """
    delta = params.liu_west_delta
    a = (3.0 * delta - 1.0) / (2.0 * delta)
    h2 = 1.0 - a * a
    w32 = None if w is None else w.astype(DTYPE)

    def mean(x: np.ndarray) -> float:
        return float(x.mean()) if w32 is None else float(np.dot(w32, x))

    def mean_product(x: np.ndarray, y: np.ndarray) -> float:  # no temporary when unweighted
        return float(np.dot(x, y)) / x.size if w32 is None else float(np.dot(w32, x * y))

    mu_m, mu_e = mean(mass), mean(eta)
    dm = mass - DTYPE(mu_m)
    de = eta - DTYPE(mu_e)
    V01 = mean_product(dm, de)
    V00 = mean_product(dm, dm)
    V11 = mean_product(de, de)
    # floor at the paper's kernel σ² /100 so a collapsed cloud can still spread
    V00 = max(V00, 1e-2 * params.kernel_m ** 2)
    V11 = max(V11, 1e-2 * params.sigma_kernel_eta ** 2)
    # a cloud on a line (few distinct ancestors) has |corr| = 1, above it in float32 round-off
    V01 = float(np.clip(V01, -0.999 * np.sqrt(V00 * V11), 0.999 * np.sqrt(V00 * V11)))
    V = np.array([[V00, V01], [V01, V11]])
    L = np.linalg.cholesky(h2 * V + 1e-12 * np.eye(2))
    return a, mu_m, mu_e, L, dm, de


def liu_west(p: PointMassState, params: FilterParams, z: np.ndarray,
             w: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(m, η) moved by the Liu–West kernel: a θ + (1 − a) θ̄ + N(0, h² V) (``core.mass.filter``)."""
    n = len(p)
    a, mu_m, mu_e, L, dm, de = liu_west_moments(p.mass_kg, p.eta, params, w)
    prod = np.empty_like(dm)
    # a θ + (1 − a) θ̄ = θ̄ + a (θ − θ̄), on the centred values in place
    dm *= DTYPE(a)
    dm += DTYPE(mu_m)
    np.multiply(z[:n], DTYPE(L[0, 0]), out=prod)
    dm += prod
    de *= DTYPE(a)
    de += DTYPE(mu_e)
    np.multiply(z[:n], DTYPE(L[1, 0]), out=prod)
    de += prod
    np.multiply(z[n:2 * n], DTYPE(L[1, 1]), out=prod)
    de += prod
    return dm, de
