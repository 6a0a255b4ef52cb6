"""The posterior of (m, η) on one climb segment without a kernel: a check on the particle filter.

The particle filter moves m and η with a kernel at every step (eq. 40 or Liu–West), and so
forgets what the start of the segment said about the place along the m–η ridge
(docs/models/mass.md, "What
either kernel costs"). This module computes what the same model, data and prior say with m and
η held fixed, as static parameters:

    p(m, η | y_0:T) ∝ p(y_1:T | y_0, m, η) · π(m, η)

- p(y_1:T | y_0, m, η): the evidence of the other eight states (position, altitude, airspeed,
  vertical rate, wind) under the filter's own process model (eq. 13–26, AR(1) of eq. 18–19,
  the heading kernel σ_ψ of eq. 40 as process noise on the airspeed's direction) and noise
  model (eq. 38), computed by an extended Kalman filter per (m, η) node: a Gaussian
  approximation where the particle filter estimates it by Monte Carlo
  (``scripts/mass_reference_posterior.py``; they agree to about 1 nat near the ridge, tested).
  The initial covariance is the particle filter's (Algorithm 1 line 9: N(y_0, Σ_n), the
  airspeed drawn as ground speed minus wind); the Jacobian is taken by forward differences.
  The covariance's time update and the measurement update run compiled
  (``core.mass.ekf_compiled``) when ``FilterParams.compiled`` and numba is installed.
- π(m, η): the filter's prior: m ~ U(OEW, MTOW) (line 6), η ~ U(η_min(m), 1) (eq. 27, or the
  reduced-thrust take-off band), times τ ~ N(1, σ_T²) cut at ±2.5 σ_T (the thrust-model error;
  ``core.mass.filter``).

The grid: ``masses`` cell centres over [OEW, MTOW]; at each mass, η is searched coarsely around the
ridge (eq. 21 solved for η at every second, :func:`ridge_centre`), then finely around the coarse
maximum, over the η the coarse pass found within ``FINE_DROP`` nats of it at that mass (the
likelihood's width in η at one mass is ~0.001–0.005); each node's weight carries its row's η step.
This is not in the paper: it is a tool to tell a kernel's bias from what the data allow."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import overload

import numpy as np

import core.mass.ekf_compiled as ekf_compiled
from core.mass.dynamics import Conditions, PointMassState, acceleration, ridge_eta
from core.mass.noise import Y0_FALLBACK, Observable
from core.mass.params import ETA_ALLOWANCE_SIGMAS, FilterParams, Observation
from core.mass.performance import Performance

COARSE_HALF_WIDTH = 0.08  # η either side of the ridge centre, first pass
COARSE_POINTS = 33
COARSE_STEP = 2 * COARSE_HALF_WIDTH / (COARSE_POINTS - 1)
FINE_POINTS = 41  # η nodes of the second pass, around the first pass's maximum
FINE_DROP = 15.0  # nats: the second pass spans the first pass's nodes within this of the maximum


@dataclass(frozen=True)
class SegmentPosterior:
    """p(m, η | y) on a grid: ``masses_kg`` (M,), ``eta`` (M, E) nodes at each mass."""

    masses_kg: np.ndarray
    eta: np.ndarray
    log_likelihood: np.ndarray  # (M, E), log p(y_1:T | y_0, m, η)
    prior: np.ndarray  # (M, E), π(m, η) (density)
    weights: np.ndarray  # (M, E), posterior mass of each node, sums to 1

    @property
    def mass_kg(self) -> float:
        return float(np.sum(self.weights.sum(axis=1) * self.masses_kg))

    @property
    def mass_std_kg(self) -> float:
        d = self.masses_kg - self.mass_kg
        return float(np.sqrt(np.sum(self.weights.sum(axis=1) * d * d)))

    @property
    def eta_mean(self) -> float:
        return float(np.sum(self.weights * self.eta))

    @property
    def eta_std(self) -> float:
        d = self.eta - self.eta_mean
        return float(np.sqrt(np.sum(self.weights * d * d)))

    def to_json(self) -> dict[str, float]:
        """m, η and their σ, under ``MassEstimate``'s names."""
        return {"mass_kg": self.mass_kg, "mass_std_kg": self.mass_std_kg, "eta": self.eta_mean,
                "eta_std": self.eta_std}

    def ridge(self, share: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
        """The whole segment's m–η ridge: the most likely η at each mass, over the masses whose
        posterior share is at least ``share`` of the largest."""
        marginal = self.mass_marginal
        keep = marginal >= share * marginal.max()
        rows = np.flatnonzero(keep)
        return self.masses_kg[rows], self.eta[rows, self.log_likelihood[rows].argmax(axis=1)]

    @property
    def mass_marginal(self) -> np.ndarray:
        """Posterior mass of each grid mass (M,)."""
        return self.weights.sum(axis=1)


@overload
def ridge_centre(observations: Sequence[Observation], params: FilterParams,
                 mass_kg: float) -> float: ...


@overload
def ridge_centre(observations: Sequence[Observation], params: FilterParams,
                 mass_kg: np.ndarray) -> np.ndarray: ...


def ridge_centre(observations: Sequence[Observation], params: FilterParams,
                 mass_kg: float | np.ndarray) -> float | np.ndarray:
    """η of the m–η ridge at ``mass_kg`` (one mass, or an array of them at once): eq. 21
    solved for η at every observed second, with the airspeed's straight-line trend as the
    acceleration, averaged."""
    obs = [o for o in observations if np.isfinite([o.z_m, o.vgx_ms, o.vgy_ms, o.vz_ms]).all()]
    t = np.array([o.t for o in obs])
    va = np.array([np.hypot(o.vgx_ms - _or0(o.vwx_ms), o.vgy_ms - _or0(o.vwy_ms)) for o in obs])
    accel = float(np.polyfit(t - t[0], va, 1)[0]) if len(obs) > 1 else 0.0
    masses = np.atleast_1d(np.asarray(mass_kg, dtype=np.float64))
    etas = np.stack([ridge_eta(masses, params.perf, o.z_m, float(np.hypot(v, o.vz_ms)),
                               o.vz_ms, accel, params.conditions(o))
                     for o, v in zip(obs, va, strict=True)], axis=1)  # (masses, seconds)
    centre = etas.mean(axis=1)
    return float(centre[0]) if np.ndim(mass_kg) == 0 else centre


def _finite(ll: np.ndarray) -> np.ndarray:
    """A node whose filter failed (NaN) counts as impossible."""
    return np.where(np.isfinite(ll), ll, -np.inf)


def _or0(x: float) -> float:
    return x if np.isfinite(x) else 0.0


def prior_density(mass_kg: np.ndarray, eta: np.ndarray, params: FilterParams) -> np.ndarray:
    """π(m, η) of the particle filter (module docstring), up to a constant; m in [OEW, MTOW]."""
    low = np.broadcast_to(params.eta_bounds(mass_kg, widened=False)[0], np.shape(eta))
    eta = np.asarray(eta, dtype=np.float64)
    width = np.maximum(1.0 - low, 1e-9)
    s = params.thrust_error
    if s == 0.0:
        return ((eta >= low) & (eta <= 1.0)) / width
    # η = u τ: ∫ U(u; low, 1) N(η/u; 1, s²)/u du by the midpoint rule over u
    u = low[..., None] + (np.arange(200) + 0.5)[None, :] / 200 * width[..., None]
    z = (eta[..., None] / u - 1.0) / s
    phi = np.where(np.abs(z) <= ETA_ALLOWANCE_SIGMAS, np.exp(-0.5 * z * z), 0.0)
    return (phi / u).mean(axis=-1) / (s * np.sqrt(2.0 * np.pi))


def _initial(y0: Observation, params: FilterParams, nodes: int
             ) -> tuple[np.ndarray, np.ndarray]:
    """x_0 (G, 8) and P_0 (G, 8, 8) as the particle filter draws them (line 9)."""
    y = y0.vector.copy()
    var = params.noise.sigmas ** 2 + np.asarray(y0.extra_var)
    for j, (mu, s) in Y0_FALLBACK.items():  # as the particle filter's initialise
        if not np.isfinite(y[j]):
            y[j], var[j] = mu, s * s
    x = np.array([0.0, 0.0, y[Observable.Z], y[Observable.VGX] - y[Observable.VWX],
                  y[Observable.VGY] - y[Observable.VWY], y[Observable.VZ], y[Observable.VWX],
                  y[Observable.VWY]])
    p = np.diag(var.astype(np.float64))
    p[3, 3] += var[Observable.VWX]  # v_a = ṽ_g − ṽ_w
    p[4, 4] += var[Observable.VWY]
    p[3, 6] = p[6, 3] = -var[Observable.VWX]
    p[4, 7] = p[7, 4] = -var[Observable.VWY]
    return np.repeat(x[None], nodes, axis=0), np.repeat(p[None], nodes, axis=0)


# state order of the EKF: x, y, z, v_ax, v_ay, v_z, v_wx, v_wy; observation order: Observable
OBSERVE = np.eye(8)
OBSERVE[Observable.VGX, 6] = OBSERVE[Observable.VGY, 7] = 1.0  # ṽ_g = v_a + v_w (eq. 34)
OBSERVED_STATES = [np.flatnonzero(row) for row in OBSERVE]  # the states each observable sums


def log_likelihood(observations: Sequence[Observation], params: FilterParams,
                   mass_kg: np.ndarray, eta: np.ndarray,
                   fuel_burnt_kg: np.ndarray | None = None) -> np.ndarray:
    """log p(y_1:T | y_0, m, η) of each node (m_g, η_g) by an extended Kalman filter (G,).

    ``fuel_burnt_kg`` (T,) or (G, T): the fuel burnt by each observation since the time m
    refers to; the step from observation i − 1 flies at m_g minus its fuel (None: constant m).
    """
    m0 = np.asarray(mass_kg, dtype=np.float64).ravel()
    e = np.asarray(eta, dtype=np.float64).ravel()
    nodes, ar = m0.size, params.ar
    burnt = np.zeros((nodes, len(observations))) if fuel_burnt_kg is None else \
        np.broadcast_to(np.asarray(fuel_burnt_kg, dtype=np.float64),
                        (nodes, len(observations)))
    x, p = _initial(observations[0], params, nodes)
    ox, oy = observations[0].x_m, observations[0].y_m
    sigma_psi = np.deg2rad(params.sigma_kernel_psi_deg)
    compiled = params.compiled and ekf_compiled.AVAILABLE  # else numpy's, its reference
    if compiled:
        p = np.ascontiguousarray(p.transpose(1, 2, 0))  # node-last (8, 8, G)
    total = np.zeros(nodes)
    t_prev = observations[0].t
    for i, o in enumerate(observations[1:], start=1):
        dt, t_prev = o.t - t_prev, o.t
        cond = params.conditions(o)
        alpha = np.array([ar.alpha_vz, ar.alpha_wx, ar.alpha_wy]) ** dt
        m = m0 - burnt[:, i - 1]

        fx, jac = _moved(x, m, e, params, dt, cond, alpha)
        q_diag = np.zeros(8)
        q_diag[5:8] = np.array([ar.sigma_vz, ar.sigma_wx, ar.sigma_wy]) ** 2 * dt
        g = np.column_stack([fx[:, 4], -fx[:, 3]])  # d v_a / d ψ (lines 26–28)
        if compiled:  # node-last: J[i, k, g]
            p = ekf_compiled.predict(p, jac, q_diag, g.T, sigma_psi ** 2)
        else:
            q = np.zeros((nodes, 8, 8))
            q[:, np.arange(8), np.arange(8)] = q_diag
            q[:, 3:5, 3:5] += sigma_psi ** 2 * g[:, :, None] * g[:, None, :]
            jg = jac.transpose(2, 0, 1)
            p = jg @ p @ jg.transpose(0, 2, 1) + q
        x = fx
        y = o.vector.copy()
        y[Observable.X] -= ox
        y[Observable.Y] -= oy
        if not np.isfinite(y).any():
            continue
        r = params.noise.sigmas ** 2 + np.asarray(o.extra_var)
        if compiled:
            xt = np.ascontiguousarray(x.T)
            total += ekf_compiled.update(xt, p, y, r, OBSERVED_STATES)
            x = xt.T
        else:
            x, p, ll = update(x, p, y, r)
            total += ll
    return total


def _moved(x: np.ndarray, m: np.ndarray, e: np.ndarray, params: FilterParams, dt: float,
           cond: Conditions, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f(x) of eq. 13–19 (their mean, (G, 8)) and its Jacobian node-last, J[i, k, g].

    Only the acceleration of eq. 20–26 is not linear: it depends on z, v_ax, v_ay, v_z, whose
    columns take forward differences of it (five evaluations in one call); the others are
    eq. 15–19's coefficients.
    """
    nodes = x.shape[0]
    hs = [1e-5 * max(1.0, float(np.abs(x[:, k]).mean())) for k in range(8)]
    moved = (2, 3, 4, 5)  # z, v_ax, v_ay, v_z
    s = np.repeat(x[None], 5, axis=0)
    for i, k in enumerate(moved, start=1):
        s[i, :, k] += hs[k]
    s = s.reshape(5 * nodes, 8)
    st = PointMassState(np.tile(m, 5), np.tile(e, 5), *(s[:, k] for k in range(8)))
    ax, ay = (a.reshape(5, nodes) for a in acceleration(st, params.perf, cond))
    fx = np.column_stack([x[:, 0] + (x[:, 3] + x[:, 6]) * dt, x[:, 1] + (x[:, 4] + x[:, 7]) * dt,
                          x[:, 2] + x[:, 5] * dt, x[:, 3] + ax[0] * dt, x[:, 4] + ay[0] * dt,
                          x[:, 5:8] * alpha])  # eq. 15–17, then 18–19's mean
    jac = np.zeros((8, 8, nodes))
    jac[np.arange(8), np.arange(8)] = 1.0
    for k, j in ((3, 0), (6, 0), (4, 1), (7, 1), (5, 2)):  # eq. 15–16: position, altitude
        jac[j, k] = dt
    for i, k in enumerate(moved, start=1):  # eq. 17: v_a + a(z, v_a, v_z) dt
        jac[3, k] += (ax[i] - ax[0]) / hs[k] * dt
        jac[4, k] += (ay[i] - ay[0]) / hs[k] * dt
    for k, a_k in zip((5, 6, 7), alpha, strict=True):  # eq. 18–19
        jac[k, k] = a_k
    return fx, jac


def update(x: np.ndarray, p: np.ndarray, y: np.ndarray, r: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The EKF's measurement update of every node: (x, P, log N(y; h(x), S)) after the finite
    components of ``y`` (observation order) with variances ``r``. R is diagonal, so the
    components go in one at a time, a scalar S each and no matrix inverse: the same update and
    likelihood as all at once. ``p`` is updated in place."""
    ll = np.zeros(x.shape[0])
    for j in np.flatnonzero(np.isfinite(y)):
        cols = OBSERVED_STATES[j]
        hp = p[:, cols[0], :] if len(cols) == 1 else p[:, cols, :].sum(axis=1)  # h P
        s_var = hp[:, cols].sum(axis=1) + r[j]  # h P hᵀ + r
        innovation = y[j] - x[:, cols].sum(axis=1)
        ll -= 0.5 * (innovation * innovation / s_var + np.log(s_var) + np.log(2.0 * np.pi))
        gain = hp / s_var[:, None]  # P hᵀ / S (P symmetric)
        x = x + gain * innovation[:, None]
        p -= gain[:, :, None] * hp[:, None, :]
    return x, 0.5 * (p + p.transpose(0, 2, 1)), ll


def segment_posterior(observations: Sequence[Observation], params: FilterParams,
                      masses: int = 60) -> SegmentPosterior:
    """p(m, η | y) on one segment, on ``masses`` masses × ``FINE_POINTS`` η (module doc)."""
    if len(observations) < 2:
        raise ValueError("the segment posterior needs at least two observations")
    return pieces_posterior([(observations, None)], params, masses)


Piece = tuple[Sequence[Observation], "np.ndarray | None"]


def mass_grid(perf: Performance, masses: int) -> np.ndarray:
    """The posterior's masses: the middles of ``masses`` equal cells of [OEW, MTOW]."""
    step = (perf.mtow_kg - perf.oew_kg) / masses
    return perf.oew_kg + (np.arange(masses) + 0.5) * step


def pieces_posterior(pieces: Sequence[Piece], params: FilterParams, masses: int = 60
                     ) -> SegmentPosterior:
    """p(m, η | y) of several segments that share m (less each piece's fuel burnt, per
    observation: (T,), or (masses, T) for each mass of :func:`mass_grid`; None: none) and η:
    the sum of their log-likelihoods times one prior.

    The grid is the segment posterior's; the coarse η window at each mass spans every piece's
    ridge centre (±``COARSE_HALF_WIDTH``) at ``COARSE_STEP``.
    """
    pieces = [(obs, fuel) for obs, fuel in pieces if len(obs) >= 2]
    if not pieces:
        raise ValueError("the posterior needs a piece of at least two observations")
    grid_m = mass_grid(params.perf, masses)
    centres = np.array([ridge_centre(obs, params, grid_m - _mean(fuel)) for obs, fuel in pieces])
    low = centres.min(axis=0) - COARSE_HALF_WIDTH
    span = centres.max(axis=0) + COARSE_HALF_WIDTH - low
    points = max(COARSE_POINTS, int(np.ceil(span.max() / COARSE_STEP)) + 1)
    coarse = low[:, None] + span[:, None] * np.linspace(0.0, 1.0, points)[None, :]
    ll = _summed(pieces, params, grid_m, coarse)
    if not np.isfinite(ll).any():
        raise ValueError("the segment's likelihood is not finite at any (m, η)")
    best = coarse[np.arange(masses), ll.argmax(axis=1)]
    near = ll >= ll.max(axis=1, keepdims=True) - FINE_DROP
    # per mass: one coarse step beyond the farthest node within FINE_DROP of the row's maximum
    half = np.where(near, np.abs(coarse - best[:, None]), 0.0).max(axis=1) \
        + span / (points - 1)
    fine = best[:, None] + half[:, None] * np.linspace(-1.0, 1.0, FINE_POINTS)[None, :]
    ll = _summed(pieces, params, grid_m, fine)
    prior = prior_density(grid_m[:, None], fine, params)
    with np.errstate(divide="ignore"):
        log_post = ll - ll.max() + np.log(prior)
    if not np.isfinite(ll).any() or not np.isfinite(log_post).any():
        raise ValueError("the segment's likelihood lies outside the prior of eq. 27 everywhere")
    w = np.exp(log_post - log_post.max()) * half[:, None]  # × the row's η step
    return SegmentPosterior(grid_m, fine, ll, prior, w / w.sum())


def _mean(fuel: np.ndarray | None) -> float | np.ndarray:
    """A piece's mean fuel burnt: one number, or one per mass (fuel per mass)."""
    if fuel is None:
        return 0.0
    return np.mean(fuel, axis=-1) if np.ndim(fuel) == 2 else float(np.mean(fuel))


def _summed(pieces: Sequence[Piece], params: FilterParams, grid_m: np.ndarray,
            eta: np.ndarray) -> np.ndarray:
    """Σ over pieces of log p(y | m, η) at every (grid_m[i], eta[i, j]), NaN as impossible."""
    rows, cols = eta.shape
    total = np.zeros((rows, cols))
    for obs, fuel in pieces:
        per_node = fuel if fuel is None or np.ndim(fuel) == 1 else np.repeat(fuel, cols, axis=0)
        total += _finite(log_likelihood(obs, params, np.repeat(grid_m, cols), eta,
                                        per_node).reshape(rows, cols))
    return total
