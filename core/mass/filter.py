"""The SIR particle filter of Sun et al. (Algorithm 1) for mass m and thrust setting η.

One step, :func:`step`, takes the resampled particles of time t−1 and the observation y_t:

1. state evolution x_t = f(x_{t−1}) + ν (eq. 13–26; Algorithm 1 lines 18–20),
2. stochastic kernel on m, η and heading ψ (eq. 40; lines 21–28),
3. weights w ∝ p(y_t | x_t) (eq. 39; lines 12–14), in the log domain, normalised by
   log-sum-exp, with the effective sample size 1/Σw²,
4. the weighted mean and standard deviation of m and η (eq. 8),
5. resampling by name (``core.resampling``; lines 15–17), weights back to 1/N.

Before resampling the step also reports its share of the log evidence log p(y_t | y_1:t−1) and
the predictive PIT of each observed component (``core.mass.consistency``).

Resampling every step is the paper's (Algorithm 1). ``FilterParams.resample_below`` = r < 1
resamples only when ESS < r·N and otherwise carries the normalised weights into the next
step (w_t ∝ w_{t−1} p(y_t | x_t)); the kernel still moves every particle every step. A
documented deviation: it slows the collapse of the (static) m, η onto few ancestors, which
is what makes runs with different seeds disagree by more than their reported σ
(docs/models/mass.md).

Kernel on m and η (``FilterParams.kernel``):

- ``"paper"``: eq. 40 as written, a random walk of σ_m = 0.004 (MTOW − OEW) and σ_η = 0.0006
  per step. On V.A it makes m, η a slowly drifting state: the cloud collapses onto few
  ancestors along the m–η ridge (a heavier aircraft with more thrust climbs alike) and its
  position on the ridge wanders with the seed (runs 58.6–62.8 t at 200k particles).
- ``"liu-west"`` (Liu & West 2001; a documented deviation, the default, ``MassSettings``):
  θ = (m, η) moves to a θ + (1 − a) θ̄ + N(0, h² V), with θ̄, V the weighted mean and
  covariance of the cloud, a = (3δ − 1)/(2δ), h² = 1 − a². It keeps the cloud's mean and
  covariance; V is floored at 1 % of the paper's kernel variance so a collapsed cloud can
  still spread. δ = 0.8 (a = 0.875, h = 0.48), lower than Liu & West's 0.95–0.99: the 8-dim
  likelihood leaves an ESS of ~10 % every step, and a larger h regenerates the (m, η)
  diversity that each resampling loses (measured on V.A: docs/models/mass.md). Either kernel forgets
  what the segment's start says about the place along the m–η ridge, which then follows
  eq. 27's prior (measured: docs/models/mass.md, ``scripts/mass_reference_posterior.py``). The
  heading
  kernel (σ_ψ) is the paper's in both.

Algorithm 1 weighs at t = 0 first; here the initial particles (lines 1–11) are already drawn
from N(y_0, Σ_n), so weighing them again against y_0 would count y_0 twice: the first weighing
is at y_1. The loop is otherwise Algorithm 1's, rotated to start at the evolution.

Thrust-model error (``FilterParams.thrust_error`` = σ_T, a documented deviation). m and η are
nearly unidentifiable from one climb: a heavier aircraft with more thrust climbs alike (the
m–η ridge), so any error of the thrust model moves the mass along the ridge, by 1.3–2.2 times
the thrust error. The state η is therefore the *effective* setting η τ, the pilot's times the
model's error τ ~ N(1, σ_T²) (cut at ±2.5 σ_T): η = U(η_min(m), 1) · τ at initialisation, and
bounds [η_min(m) (1 − 2.5 σ_T), 1 + 2.5 σ_T] after each kernel step (σ_T = 0: eq. 27). The
reported ±2σ then includes what the thrust model does not know.

Take-off thrust (``FilterParams.takeoff_eta_floor`` = η_TO, a documented deviation). Eq. 27
ties η to the mass (η ≥ 0.95 for an A320 at 69 t), but airlines take off at reduced (flex,
derated) thrust as a rule, down to 75 % of the rated thrust (FAA AC 25-13, EASA AMC 25-13),
whatever the mass. With η_TO set, on the take-off segment with σ_T > 0 the prior is
η = U(η_TO, 1) · τ, bounds [η_TO (1 − 2.5 σ_T), 1 + 2.5 σ_T]; None (default) and σ_T = 0: eq. 27.

Choices where the paper is silent (documented and tested):

- Eq. 27 (widened, above) holds at initialisation (lines 6–8) and, m clipped to [OEW, MTOW]
  and η to those bounds after each kernel step, at every step.
- Observations missing at a step (NaN) are left out of eq. 39 for that step. An observation may
  carry extra variance (``extra_var``, e.g. the wind profile's) added to Σ_n's diagonal.
- Kernel on heading (line 27): the airspeed vector is rotated by dψ, its magnitude kept.
- Gaussian draws are Box–Muller from float32 uniforms (tails cut at ±5.8 σ, immaterial for a
  process and kernel noise): at initialisation from the run's generator
  (``kernel.gaussian``), at each step from Philox streams keyed by a draw of that generator,
  one per chunk of particles, with ln, cos and sin in float32 arithmetic
  (``core.mass.normals``), so that the compiled pass draws them itself, on every core, and a
  run is the same for any number of threads.
- Particles are float32 (mass too: its step is 0.004 kg at 60 t; the kernel σ is 130 kg),
  positions relative to the first observation to keep them small. Means and standard
  deviations of m and η are accumulated in float64.

The step is pure: the input state is not modified, new arrays are returned. A snapshot holds
a display subsample of the particles (every k-th particle with k = ⌈N/display_max⌉, the same
indices at every step), their normalised log-weights and the ancestors drawn for the same slots.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

import core.mass.fused as fused
import core.mass.fused_resample as fused_resample
from core.mass.consistency import StepConsistency, evidence_increment, predictive_pit
from core.mass.dynamics import (
    STATE_FIELDS,
    Conditions,
    PointMassState,
    propagate,
)
from core.mass.kernel import gaussian, liu_west, liu_west_moments
from core.mass.likelihood import log_likelihood
from core.mass.noise import Y0_FALLBACK, Observable
from core.mass.normals import cos_sin, step_key, step_normals
from core.mass.params import DTYPE, ETA_ALLOWANCE_SIGMAS, FilterParams, Observation
from core.mass.settings import KERNELS
from core.mass.snapshot import MassSnapshot, predicted_observation, weighted_mean_std
from core.mass.step_weights import Moments, cloud_moments, normalise
from core.resampling import RESAMPLERS, resample
from core.thinning import every_kth
from core.threads import beside

BESIDE_MIN = 1 << 16  # particles from which the resampling runs beside the predictive check


@dataclass(frozen=True)
class FilterState:
    """Particles at time t, positions relative to origin; equally weighted after a resampling.

    ``log_weights``: normalised log w carried to the next step when the step did not resample
    (``FilterParams.resample_below``); None means equal weights 1/N.
    """

    t: float
    particles: PointMassState
    origin_xy: tuple[float, float]  # m, subtracted from observed x, y
    log_weights: np.ndarray | None = None


def initialise(y0: Observation, params: FilterParams, rng: np.random.Generator) -> FilterState:
    """Algorithm 1 lines 1–11: m ~ U(OEW, MTOW), η ~ U(η_min(m), 1), the rest ~ N(y_0, Σ_n).

    The airspeed is drawn as ṽ_g − ṽ_w (eq. 34 inverted, line 3); where y_0 lacks the wind it
    is taken as 0 ± 10 m/s, where it lacks v_z as 0 ± 5 m/s.
    """
    n, perf = params.particles, params.perf
    y = y0.vector
    sig = np.sqrt(params.noise.sigmas ** 2 + np.asarray(y0.extra_var))
    for j, (mu, s) in Y0_FALLBACK.items():
        if not np.isfinite(y[j]):
            y[j], sig[j] = mu, s
    if not np.all(np.isfinite(y[[Observable.X, Observable.Y, Observable.Z, Observable.VGX,
                                 Observable.VGY]])):
        raise ValueError("the first observation needs position, altitude and ground velocity")
    mass = rng.uniform(perf.oew_kg, perf.mtow_kg, n)  # line 6
    eta = rng.uniform(params.eta_bounds(mass, widened=False)[0], 1.0)  # l. 7–8, eq. 27
    if params.thrust_error > 0.0:  # effective η = η τ, τ ~ N(1, σ_T²) (module docstring)
        tau = 1.0 + params.thrust_error * np.clip(rng.standard_normal(n),
                                                  -ETA_ALLOWANCE_SIGMAS, ETA_ALLOWANCE_SIGMAS)
        eta *= tau
    z = gaussian(rng, 8 * n).reshape(8, n)
    origin = {Observable.X: y0.x_m, Observable.Y: y0.y_m}
    draw = [DTYPE(y[j] - origin.get(j, 0.0)) + DTYPE(sig[j]) * z[j] for j in Observable]  # l. 9
    vwx, vwy = draw[Observable.VWX], draw[Observable.VWY]
    particles = PointMassState(
        mass_kg=mass.astype(DTYPE), eta=eta.astype(DTYPE), x_m=draw[Observable.X],
        y_m=draw[Observable.Y], z_m=draw[Observable.Z], vax_ms=draw[Observable.VGX] - vwx,
        vay_ms=draw[Observable.VGY] - vwy, vz_ms=draw[Observable.VZ], vwx_ms=vwx, vwy_ms=vwy)
    return FilterState(t=y0.t, particles=particles, origin_xy=(y0.x_m, y0.y_m))


def _kernel(p: PointMassState, params: FilterParams, z: np.ndarray,
            w: np.ndarray | None = None) -> PointMassState:
    """Eq. 40 and Algorithm 1 lines 21–28 with 3N standard normals z, then eq. 27's bounds.

    ``w``: the particles' normalised weights when they are not equally weighted (Liu–West).
    """
    n, perf = len(p), params.perf
    if params.kernel == "liu-west":
        mass, eta = liu_west(p, params, z, w)
    elif params.kernel == "paper":
        mass = p.mass_kg + DTYPE(params.kernel_m) * z[:n]  # line 23
        eta = p.eta + DTYPE(params.sigma_kernel_eta) * z[n:2 * n]  # line 25
    else:
        raise ValueError(f"unknown kernel {params.kernel!r}: paper or liu-west")
    np.clip(mass, perf.oew_kg, perf.mtow_kg, out=mass)
    low, high = params.eta_bounds(mass)
    np.clip(eta, low.astype(DTYPE), DTYPE(high), out=eta)
    dpsi = z[2 * n:]
    dpsi *= DTYPE(np.deg2rad(params.sigma_kernel_psi_deg))  # line 26
    c, s = cos_sin(dpsi)  # the compiled pass's arithmetic cos and sin (core.mass.normals)
    # lines 27–28: rotate v_a by dψ (ψ clockwise from north): |v_a| kept
    vax = p.vax_ms * c + p.vay_ms * s
    vay = p.vay_ms * c - p.vax_ms * s
    return p.replace(mass_kg=mass, eta=eta, vax_ms=vax, vay_ms=vay)


def propagate_weigh(p: PointMassState, params: FilterParams, dt: float, cond: Conditions,
                    key: np.ndarray, y: np.ndarray, var: np.ndarray, prev_w: np.ndarray | None,
                    every: int = 0
                    ) -> tuple[PointMassState, np.ndarray, np.ndarray, PointMassState | None]:
    """Lines 18–28 and 13 of Algorithm 1 with the 6N normals of the Philox ``key``
    (``normals.step_normals``): (prior after the kernel, log p(y_t | x_t) float32, E[h(x_t)]
    under the previous weights ``prev_w``, the prior's particles 0, every, 2·every, … for the
    display, or None at every = 0).

    One compiled pass (``core.mass.fused``), which draws the normals itself, when
    ``params.compiled`` and numba is installed, else the numpy functions, which are its
    reference.
    """
    if params.compiled and fused.AVAILABLE:
        if params.kernel not in KERNELS:
            raise ValueError(f"unknown kernel {params.kernel!r}: paper or liu-west")
        moments = liu_west_moments(p.mass_kg, p.eta, params, prev_w)[:4] \
            if params.kernel == "liu-west" else None
        return fused.propagate_weigh(
            p, params.perf, params.ar, dt, cond, key,
            fused.kernel_coefficients(params.kernel, params.kernel_m, params.sigma_kernel_eta,
                                      moments),
            params.eta_band(), float(np.deg2rad(params.sigma_kernel_psi_deg)), y, var, prev_w,
            every)
    n = len(p)
    eps = step_normals(key, n).reshape(-1)
    prior = propagate(p, params.perf, params.ar, dt, eps[:n], eps[n:2 * n], eps[2 * n:3 * n],
                      cond)  # eq. 13–26, lines 18–20
    prior = _kernel(prior, params, eps[3 * n:], prev_w)  # eq. 40, lines 21–28 (eps changed)
    pred = predicted_observation(prior, None if prev_w is None else prev_w.astype(DTYPE))
    sample = prior.take(np.arange(0, n, every)) if every > 0 else None
    return prior, log_likelihood(prior, y, var), pred, sample  # eq. 39, line 13


def step(state: FilterState, obs: Observation, params: FilterParams,
         rng: np.random.Generator) -> tuple[FilterState, MassSnapshot]:
    """One SIR step of Algorithm 1 (module docstring); pure: ``state`` is not modified."""
    n = len(state.particles)
    dt = float(obs.t - state.t)
    if dt <= 0.0:
        raise ValueError(f"observations must move forward in time (dt = {dt} s)")
    compiled = params.compiled and fused.AVAILABLE
    key = step_key(rng)  # the step's normals: Philox streams per chunk (core.mass.normals)
    prev_w = None if state.log_weights is None else np.exp(state.log_weights)
    y = obs.vector
    y[Observable.X] -= state.origin_xy[0]
    y[Observable.Y] -= state.origin_xy[1]
    var = params.noise.sigmas ** 2 + np.asarray(obs.extra_var)  # eq. 38 (+ profile variance)
    shown = every_kth(n, params.display_max)
    every = int(shown[1]) if shown.size > 1 else n
    prior, logw, pred, shown_particles = propagate_weigh(
        state.particles, params, dt, params.conditions(obs), key, y, var, prev_w,
        every)  # the display subsample: every_kth's particles
    if state.log_weights is not None:  # not resampled last step: w_t ∝ w_{t−1} p(y_t | x_t)
        logw = logw + state.log_weights
    w, log_sum = normalise(logw)  # line 14, log-sum-exp

    def draw() -> np.ndarray:  # lines 15–17, the same draws on either path
        return fused_resample.residual(w, rng) if compiled and params.resampling == "residual" \
            else resample(params.resampling, w, rng)

    def moments() -> Moments:  # ESS and eq. 8
        return cloud_moments(w, prior.mass_kg, prior.eta)

    # the ESS decides whether to resample: first, unless the step resamples whatever it is
    first = None if params.resamples(float("inf")) else moments()
    resampled = first is None or params.resamples(first[0])

    def check() -> tuple[np.ndarray, Moments]:  # the predictive check, and the moments
        return predictive_pit(prior, y, var, prev_w), (moments() if first is None else first)

    # the serial resampling on one core while the check runs on the other
    drawn, checked = beside(draw if resampled else lambda: np.empty(0, np.int64), check,
                            run=resampled and compiled and n >= BESIDE_MIN)
    pit, (ess, m_mean, m_std, e_mean, e_std) = checked
    consistency = StepConsistency(
        log_evidence=evidence_increment(log_sum, y, var, n, state.log_weights is not None),
        pit=pit)
    if resampled:
        ancestors = drawn
        posterior = fused_resample.take(prior, ancestors) if compiled \
            else prior.take(ancestors)
        carried = None
    else:  # ESS high enough: keep the weighted cloud (module docstring)
        ancestors = np.arange(n, dtype=np.int64)
        with np.errstate(divide="ignore"):
            posterior, carried = prior, np.log(w)
    logw_shown = np.log(np.maximum(w[shown], np.finfo(np.float64).tiny))
    logw_shown[w[shown] == 0.0] = -np.inf
    assert shown_particles is not None
    shown_particles = shown_particles.replace(
        x_m=shown_particles.x_m + DTYPE(state.origin_xy[0]),
        y_m=shown_particles.y_m + DTYPE(state.origin_xy[1]))
    pred[Observable.X] += state.origin_xy[0]
    pred[Observable.Y] += state.origin_xy[1]
    snapshot = MassSnapshot(
        t=obs.t, display_index=shown, particles=shown_particles, log_weights=logw_shown,
        ancestors=ancestors[shown], ess=ess, n=n, mass_mean_kg=m_mean, mass_std_kg=m_std,
        eta_mean=e_mean, eta_std=e_std, predicted=pred, observed=obs.vector,
        extra={"resampled": resampled, "perf": params.perf,
               "conditions": params.conditions(obs)}, consistency=consistency)
    return (FilterState(t=obs.t, particles=posterior, origin_xy=state.origin_xy,
                        log_weights=carried), snapshot)


def initial_snapshot(state: FilterState, obs: Observation, params: FilterParams) -> MassSnapshot:
    """The cloud of Algorithm 1 lines 1–11, uniform weights, no resampling yet."""
    p, n = state.particles, len(state.particles)
    w = np.full(n, 1.0 / n, dtype=DTYPE)
    shown = every_kth(n, params.display_max)
    sp = p.take(shown)
    sp = sp.replace(x_m=sp.x_m + DTYPE(state.origin_xy[0]),
                    y_m=sp.y_m + DTYPE(state.origin_xy[1]))
    m_mean, m_std = weighted_mean_std(w, p.mass_kg)
    e_mean, e_std = weighted_mean_std(w, p.eta)
    pred = predicted_observation(p)
    pred[[Observable.X, Observable.Y]] += state.origin_xy
    return MassSnapshot(
        t=state.t, display_index=shown, particles=sp, log_weights=np.full(shown.size,
                                                                          -np.log(n)),
        ancestors=shown.copy(), ess=float(n), n=n, mass_mean_kg=m_mean, mass_std_kg=m_std,
        eta_mean=e_mean, eta_std=e_std, predicted=pred, observed=obs.vector)


def run_mass_filter(observations: Sequence[Observation], params: FilterParams, seed: int,
                    progress: Callable[[int, int], None] | None = None
                    ) -> Iterator[MassSnapshot]:
    """Yield the initial snapshot and one per later observation; ``progress(k, total)``."""
    if params.resampling not in RESAMPLERS:
        resample(params.resampling, np.ones(1), np.random.default_rng(0))  # raises
    if len(observations) < 2:
        raise ValueError("the filter needs at least two observations")
    rng = np.random.default_rng(seed)
    state = initialise(observations[0], params, rng)
    yield initial_snapshot(state, observations[0], params)
    total = len(observations)
    for k, obs in enumerate(observations[1:], start=1):
        state, snapshot = step(state, obs, params, rng)
        if progress is not None:
            progress(k, total - 1)
        yield snapshot


__all__ = ["KERNELS", "STATE_FIELDS", "FilterParams", "FilterState", "MassSnapshot", "Observation",
           "initialise", "log_likelihood", "run_mass_filter", "step"]
