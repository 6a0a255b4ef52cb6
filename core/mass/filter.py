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
is what makes runs with different seeds disagree by more than their reported σ (README).

Kernel on m and η (``FilterParams.kernel``):

- ``"paper"``: eq. 40 as written, a random walk of σ_m = 0.004 (MTOW − OEW) and σ_η = 0.0006
  per step. On V.A it makes m, η a slowly drifting state: the cloud collapses onto few
  ancestors along the m–η ridge (a heavier aircraft with more thrust climbs alike) and its
  position on the ridge wanders with the seed (runs 58.6–62.8 t at 200k particles).
- ``"liu-west"`` (Liu & West 2001; a documented deviation, the default, ``MassSettings``):
  θ = (m, η) moves to a θ + (1 − a) θ̄ + N(0, h² V), with θ̄, V the weighted mean and
  covariance of the cloud, a = (3δ − 1)/(2δ), h² = 1 − a². It keeps the cloud's mean and
  covariance (no artificial forgetting of old data); V is floored at 1 % of the paper's
  kernel variance so a collapsed cloud can still spread. δ = 0.8 (a = 0.875, h = 0.48), lower
  than Liu & West's 0.95–0.99: the 8-dim likelihood leaves an ESS of ~10 % every step, and a
  larger h regenerates the (m, η) diversity that each resampling loses. Measured on V.A at 50k
  particles (README): 8 seeds on one flight 60.5–61.3 t with σ ≈ 1.5 t (δ 0.98: 58.6–62.0 t
  with σ ≈ 1.0 t; paper kernel 59.6–62.7 t); 10 simulated flights all within 2.6 %, every
  ±2σ covering 60 t. The heading kernel (σ_ψ) is the paper's in both.

Algorithm 1 weighs at t = 0 first; here the initial particles (lines 1–11) are already drawn
from N(y_0, Σ_n), so weighing them again against y_0 would count y_0 twice: the first weighing
is at y_1. The loop is otherwise Algorithm 1's, rotated to start at the evolution.

Choices where the paper is silent (documented and tested):

- Eq. 27 holds at initialisation (lines 6–8). After each kernel step m is clipped to
  [OEW, MTOW] and η to [η_min(m), 1], so eq. 27 holds for every particle at every step.
- Observations missing at a step (NaN) are left out of eq. 39 for that step. An observation may
  carry extra variance (``extra_var``, e.g. the wind profile's) added to Σ_n's diagonal.
- Kernel on heading (line 27): the airspeed vector is rotated by dψ, its magnitude kept.
- Gaussian draws are Box–Muller from float32 uniforms (3× faster than numpy's float32 normal
  here; tails are cut at ±5.8 σ, immaterial for a process and kernel noise).
- Particles are float32 (mass too: its step is 0.004 kg at 60 t; the kernel σ is 130 kg),
  positions relative to the first observation to keep them small. Means and standard
  deviations of m and η are accumulated in float64.

The step is pure: the input state is not modified, new arrays are returned. A snapshot holds
a display subsample of the particles (every k-th particle with k = ⌈N/display_max⌉, the same
indices at every step), their normalised log-weights and the ancestors drawn for the same slots.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from core.mass.consistency import StepConsistency, evidence_increment, predictive_pit
from core.mass.dynamics import (
    STATE_FIELDS,
    TABLE_IV,
    ARParams,
    PointMassState,
    eta_min,
    propagate,
)
from core.mass.noise import NoiseModel
from core.mass.performance import Performance
from core.mass.settings import KERNELS, PAPER_KERNEL_MASS_FRACTION, MassSettings
from core.resampling import RESAMPLERS, effective_sample_size, normalise_log_weights, resample

DTYPE = np.float32
_DEFAULTS = MassSettings()


@dataclass(frozen=True)
class Observation:
    """y_t of eq. 12 / 37 in the local frame (m, m/s); NaN where not observed."""

    t: float  # s
    x_m: float
    y_m: float
    z_m: float
    vgx_ms: float
    vgy_ms: float
    vz_ms: float
    vwx_ms: float
    vwy_ms: float
    extra_var: tuple[float, ...] = (0.0,) * 8  # added to Σ_n's diagonal, same order

    @property
    def vector(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.z_m, self.vgx_ms, self.vgy_ms, self.vz_ms,
                         self.vwx_ms, self.vwy_ms])


@dataclass(frozen=True)
class FilterParams:
    """Everything a run depends on besides the observations and the seed.

    The user's choices and their defaults come from :class:`core.mass.settings.MassSettings`
    (:meth:`from_settings`); ``perf``, ``noise`` and ``ar`` come from the flight.
    """

    perf: Performance
    noise: NoiseModel
    particles: int = _DEFAULTS.particles
    resampling: str = _DEFAULTS.resampling
    ar: ARParams = TABLE_IV
    sigma_kernel_mass_kg: float | None = _DEFAULTS.sigma_kernel_mass_kg  # kg; None: eq. 40
    sigma_kernel_eta: float = _DEFAULTS.sigma_kernel_eta  # eq. 40
    sigma_kernel_psi_deg: float = _DEFAULTS.sigma_kernel_psi_deg  # eq. 40
    display_max: int = _DEFAULTS.display_max
    resample_below: float = _DEFAULTS.resample_below  # resample when ESS < this · N; ≥ 1: always
    kernel: str = _DEFAULTS.kernel  # "paper": eq. 40 random walk; "liu-west": (docstring)
    liu_west_delta: float = _DEFAULTS.liu_west_delta  # discount δ of Liu–West (docstring)

    @classmethod
    def from_settings(cls, settings: MassSettings, perf: Performance, noise: NoiseModel,
                      ar: ARParams = TABLE_IV) -> FilterParams:
        """The parameters of a run under ``settings`` for this aircraft and noise model."""
        return cls(perf=perf, noise=noise, particles=int(settings.particles),
                   resampling=settings.resampling, ar=ar,
                   sigma_kernel_mass_kg=settings.sigma_kernel_mass_kg,
                   sigma_kernel_eta=settings.sigma_kernel_eta,
                   sigma_kernel_psi_deg=settings.sigma_kernel_psi_deg,
                   display_max=settings.display_max, resample_below=settings.resample_below,
                   kernel=settings.kernel, liu_west_delta=settings.liu_west_delta)

    def resamples(self, ess: float) -> bool:
        return self.resample_below >= 1.0 or ess < self.resample_below * self.particles

    @property
    def kernel_m(self) -> float:
        """σ of the paper kernel on the mass, kg (eq. 40, IV-A unless set)."""
        if self.sigma_kernel_mass_kg is not None:
            return self.sigma_kernel_mass_kg
        return PAPER_KERNEL_MASS_FRACTION * (self.perf.mtow_kg - self.perf.oew_kg)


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


@dataclass(frozen=True)
class MassSnapshot:
    """What one step shows: weighted particles at t before resampling, and their summary."""

    t: float  # s
    display_index: np.ndarray  # which particles of the N are shown (fixed stride)
    particles: PointMassState  # the shown particles (x, y in the global local frame)
    log_weights: np.ndarray  # normalised log w of the shown particles (log Σ_all w = 0)
    ancestors: np.ndarray  # ancestors drawn for the shown slots (indices into the N)
    ess: float  # effective sample size, 1/Σw²
    n: int  # number of particles
    mass_mean_kg: float
    mass_std_kg: float
    eta_mean: float
    eta_std: float
    predicted: np.ndarray  # E[h(x_t)] of the prior, (8,) in noise.OBSERVABLES order
    observed: np.ndarray  # y_t (8,)
    extra: dict = field(default_factory=dict)
    consistency: StepConsistency = field(default_factory=StepConsistency)  # core.mass.consistency


def display_index(n: int, display_max: int) -> np.ndarray:
    """Every k-th particle, k = ⌈n / display_max⌉."""
    k = max(1, -(-n // max(1, display_max)))
    return np.arange(0, n, k)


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


def initialise(y0: Observation, params: FilterParams, rng: np.random.Generator) -> FilterState:
    """Algorithm 1 lines 1–11: m ~ U(OEW, MTOW), η ~ U(η_min(m), 1), the rest ~ N(y_0, Σ_n).

    The airspeed is drawn as ṽ_g − ṽ_w (eq. 34 inverted, line 3); where y_0 lacks the wind it
    is taken as 0 ± 10 m/s, where it lacks v_z as 0 ± 5 m/s.
    """
    n, perf = params.particles, params.perf
    y = y0.vector
    sig = np.sqrt(params.noise.sigmas ** 2 + np.asarray(y0.extra_var))
    fallback = {5: (0.0, 5.0), 6: (0.0, 10.0), 7: (0.0, 10.0)}
    for j, (mu, s) in fallback.items():
        if not np.isfinite(y[j]):
            y[j], sig[j] = mu, s
    if not np.all(np.isfinite(y[:5])):
        raise ValueError("the first observation needs position, altitude and ground velocity")
    mass = rng.uniform(perf.oew_kg, perf.mtow_kg, n)  # line 6
    eta = rng.uniform(eta_min(mass, perf), 1.0)  # lines 7–8, eq. 27
    z = gaussian(rng, 8 * n).reshape(8, n)
    draw = [DTYPE(y[j] - (y0.x_m if j == 0 else y0.y_m if j == 1 else 0.0))
            + DTYPE(sig[j]) * z[j] for j in range(8)]  # line 9
    vwx, vwy = draw[6], draw[7]
    particles = PointMassState(
        mass_kg=mass.astype(DTYPE), eta=eta.astype(DTYPE), x_m=draw[0], y_m=draw[1],
        z_m=draw[2], vax_ms=draw[3] - vwx, vay_ms=draw[4] - vwy, vz_ms=draw[5],
        vwx_ms=vwx, vwy_ms=vwy)
    return FilterState(t=y0.t, particles=particles, origin_xy=(y0.x_m, y0.y_m))


def log_likelihood(p: PointMassState, y: np.ndarray, var: np.ndarray) -> np.ndarray:
    """log p(y | x) up to a constant, eq. 39 with diagonal Σ (eq. 38); NaN entries of y skipped.

    ``y`` is relative to the state's origin; returns float32 (N,).
    """
    predictions = (p.x_m, p.y_m, p.z_m, None, None, p.vz_ms, p.vwx_ms, p.vwy_ms)
    out = np.zeros(len(p), dtype=DTYPE)
    r = np.empty(len(p), dtype=DTYPE)
    for j in range(8):
        if not np.isfinite(y[j]):
            continue
        scale = DTYPE(np.sqrt(0.5 / var[j]))  # eq. 39: −½ rᵀ Σ⁻¹ r, Σ diagonal
        if j == 3:
            np.add(p.vax_ms, p.vwx_ms, out=r)  # eq. 34
            r -= DTYPE(y[j])
            r *= scale
        elif j == 4:
            np.add(p.vay_ms, p.vwy_ms, out=r)  # eq. 34
            r -= DTYPE(y[j])
            r *= scale
        else:  # eq. 32, 33, 35, 36
            np.multiply(predictions[j], scale, out=r)
            r -= DTYPE(y[j] * scale)
        np.square(r, out=r)
        out -= r
    return out


def _liu_west(p: PointMassState, params: FilterParams, z: np.ndarray,
              w: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(m, η) moved by the Liu–West kernel: a θ + (1 − a) θ̄ + N(0, h² V) (module docstring).

    Moments in float32 on centred values (mass σ ~ 10³ kg against a mean ~ 10⁴–10⁵ kg).
    """
    n, delta = len(p), params.liu_west_delta
    a = (3.0 * delta - 1.0) / (2.0 * delta)
    h2 = 1.0 - a * a
    w32 = None if w is None else w.astype(DTYPE)

    def mean(x: np.ndarray) -> float:
        return float(x.mean()) if w32 is None else float(np.dot(w32, x))

    mu_m, mu_e = mean(p.mass_kg), mean(p.eta)
    dm = p.mass_kg - DTYPE(mu_m)
    de = p.eta - DTYPE(mu_e)
    prod = dm * de
    V01 = mean(prod)
    np.square(dm, out=prod)
    V00 = mean(prod)
    np.square(de, out=prod)
    V11 = mean(prod)
    # floor at the paper's kernel σ² /100 so a collapsed cloud can still spread
    V00 = max(V00, 1e-2 * params.kernel_m ** 2)
    V11 = max(V11, 1e-2 * params.sigma_kernel_eta ** 2)
    # a cloud on a line (few distinct ancestors) has |corr| = 1, above it in float32 round-off
    V01 = float(np.clip(V01, -0.999 * np.sqrt(V00 * V11), 0.999 * np.sqrt(V00 * V11)))
    V = np.array([[V00, V01], [V01, V11]])
    L = np.linalg.cholesky(h2 * V + 1e-12 * np.eye(2))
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


def _kernel(p: PointMassState, params: FilterParams, z: np.ndarray,
            w: np.ndarray | None = None) -> PointMassState:
    """Eq. 40 and Algorithm 1 lines 21–28 with 3N standard normals z, then eq. 27's bounds.

    ``w``: the particles' normalised weights when they are not equally weighted (Liu–West).
    """
    n, perf = len(p), params.perf
    if params.kernel == "liu-west":
        mass, eta = _liu_west(p, params, z, w)
    elif params.kernel == "paper":
        mass = p.mass_kg + DTYPE(params.kernel_m) * z[:n]  # line 23
        eta = p.eta + DTYPE(params.sigma_kernel_eta) * z[n:2 * n]  # line 25
    else:
        raise ValueError(f"unknown kernel {params.kernel!r}: paper or liu-west")
    np.clip(mass, perf.oew_kg, perf.mtow_kg, out=mass)
    np.clip(eta, eta_min(mass, perf).astype(DTYPE), DTYPE(1.0), out=eta)
    dpsi = z[2 * n:]
    dpsi *= DTYPE(np.deg2rad(params.sigma_kernel_psi_deg))  # line 26
    c, s = np.cos(dpsi), np.sin(dpsi)
    # lines 27–28: rotate v_a by dψ (ψ clockwise from north): |v_a| kept
    vax = p.vax_ms * c + p.vay_ms * s
    vay = p.vay_ms * c - p.vax_ms * s
    return p.replace(mass_kg=mass, eta=eta, vax_ms=vax, vay_ms=vay)


def _weighted_mean_std(w32: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """Weighted mean (eq. 8) and standard deviation, float32 dots on centred values."""
    mean = float(np.dot(w32, values))  # eq. 8
    d = values - DTYPE(mean)
    np.square(d, out=d)
    return mean, float(np.sqrt(max(float(np.dot(w32, d)), 0.0)))


def predicted_observation(p: PointMassState, w: np.ndarray | None = None) -> np.ndarray:
    """E[h(x_t)] over the prior (before y_t is weighed; weights w_{t−1}, None: equal), eq. 8."""
    if w is None:
        mean = lambda a: float(a.mean(dtype=np.float64))  # noqa: E731
    else:
        mean = lambda a: float(np.dot(w, a))  # noqa: E731
    vwx, vwy = mean(p.vwx_ms), mean(p.vwy_ms)
    return np.array([mean(p.x_m), mean(p.y_m), mean(p.z_m), mean(p.vax_ms) + vwx,
                     mean(p.vay_ms) + vwy, mean(p.vz_ms), vwx, vwy])


def step(state: FilterState, obs: Observation, params: FilterParams,
         rng: np.random.Generator) -> tuple[FilterState, MassSnapshot]:
    """One SIR step of Algorithm 1 (module docstring); pure: ``state`` is not modified."""
    n = len(state.particles)
    dt = float(obs.t - state.t)
    if dt <= 0.0:
        raise ValueError(f"observations must move forward in time (dt = {dt} s)")
    eps = gaussian(rng, 6 * n)
    prior = propagate(state.particles, params.perf, params.ar, dt,
                      eps[:n], eps[n:2 * n], eps[2 * n:3 * n])  # eq. 13–26, lines 18–20
    prev_w = None if state.log_weights is None else np.exp(state.log_weights)
    prior = _kernel(prior, params, eps[3 * n:], prev_w)  # eq. 40, lines 21–28
    y = obs.vector
    y[0] -= state.origin_xy[0]
    y[1] -= state.origin_xy[1]
    var = params.noise.sigmas ** 2 + np.asarray(obs.extra_var)  # eq. 38 (+ profile variance)
    logw = log_likelihood(prior, y, var)  # eq. 39, line 13
    if state.log_weights is not None:  # not resampled last step: w_t ∝ w_{t−1} p(y_t | x_t)
        logw = logw + state.log_weights
    w, log_sum = normalise_log_weights(logw)  # line 14, log-sum-exp
    consistency = StepConsistency(
        log_evidence=evidence_increment(log_sum, y, var, n, state.log_weights is not None),
        pit=predictive_pit(prior, y, var, prev_w))
    ess = effective_sample_size(w)
    w32 = w.astype(DTYPE)
    m_mean, m_std = _weighted_mean_std(w32, prior.mass_kg)
    e_mean, e_std = _weighted_mean_std(w32, prior.eta)
    resampled = params.resamples(ess)
    if resampled:
        ancestors = resample(params.resampling, w, rng)  # lines 15–17
        posterior, carried = prior.take(ancestors), None
    else:  # ESS high enough: keep the weighted cloud (module docstring)
        ancestors = np.arange(n, dtype=np.int64)
        with np.errstate(divide="ignore"):
            posterior, carried = prior, np.log(w)
    shown = display_index(n, params.display_max)
    logw_shown = np.log(np.maximum(w[shown], np.finfo(np.float64).tiny))
    logw_shown[w[shown] == 0.0] = -np.inf
    shown_particles = prior.take(shown)
    shown_particles = shown_particles.replace(
        x_m=shown_particles.x_m + DTYPE(state.origin_xy[0]),
        y_m=shown_particles.y_m + DTYPE(state.origin_xy[1]))
    pred = predicted_observation(prior, None if prev_w is None else prev_w.astype(DTYPE))
    pred[0] += state.origin_xy[0]
    pred[1] += state.origin_xy[1]
    snapshot = MassSnapshot(
        t=obs.t, display_index=shown, particles=shown_particles, log_weights=logw_shown,
        ancestors=ancestors[shown], ess=ess, n=n, mass_mean_kg=m_mean, mass_std_kg=m_std,
        eta_mean=e_mean, eta_std=e_std, predicted=pred, observed=obs.vector,
        extra={"resampled": resampled}, consistency=consistency)
    return (FilterState(t=obs.t, particles=posterior, origin_xy=state.origin_xy,
                        log_weights=carried), snapshot)


def initial_snapshot(state: FilterState, obs: Observation, params: FilterParams) -> MassSnapshot:
    """The cloud of Algorithm 1 lines 1–11, uniform weights, no resampling yet."""
    p, n = state.particles, len(state.particles)
    w = np.full(n, 1.0 / n, dtype=DTYPE)
    shown = display_index(n, params.display_max)
    sp = p.take(shown)
    sp = sp.replace(x_m=sp.x_m + DTYPE(state.origin_xy[0]),
                    y_m=sp.y_m + DTYPE(state.origin_xy[1]))
    m_mean, m_std = _weighted_mean_std(w, p.mass_kg)
    e_mean, e_std = _weighted_mean_std(w, p.eta)
    pred = predicted_observation(p)
    pred[:2] += state.origin_xy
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
