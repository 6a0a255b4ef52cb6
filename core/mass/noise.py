"""Observation noise models Σn1–Σn4 of Sun et al. (eq. 28, Table III) and their `auto` choice.

The observation vector (eq. 12, 37) is y = (x, y, z, v_gx, v_gy, v_z, v_wx, v_wy), so
Σ_n = diag(σ_x², σ_y², σ_z², σ_vg², σ_vg², σ_vz², σ_vw², σ_vw²) (eq. 38).

`auto` rule (Table III gives one NACp and one NACv per model):
- each known category maps to its level: NACp 11/10/9/≤8 → n1/n2/n3/n4 (above 11: n1),
  NACv 4/3/2/≤1 → n1/n2/n3/n4 (NACv 0 is "unknown or > 10 m/s": n4);
- both known: the noisier of the two levels. The paper (V.A) shows that assuming less noise
  than there is traps the filter in a local optimum while assuming more only widens the
  posterior, so the conservative side is taken;
- only one known: its level;
- neither known: n3, the noisier of the paper's rule of thumb "n2 or n3" (VII-C.5).
The categories of a segment are summarised by their median (rounded down).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from core.errors import ParameterError

OBSERVABLES = ("x_m", "y_m", "z_m", "vgx_ms", "vgy_ms", "vz_ms", "vwx_ms", "vwy_ms")


class Observable(IntEnum):
    """Index of each observable in y (eq. 12, 37), Σ_n and a snapshot's ``predicted``."""

    X = 0  # east position, m
    Y = 1  # north position, m
    Z = 2  # altitude, m
    VGX = 3  # ground velocity east, m/s
    VGY = 4  # ground velocity north, m/s
    VZ = 5  # vertical rate, m/s
    VWX = 6  # wind east, m/s
    VWY = 7  # wind north, m/s


# (mean, σ) assumed where the first observation lacks v_z or the wind (the filter's initialise)
Y0_FALLBACK = {Observable.VZ: (0.0, 5.0), Observable.VWX: (0.0, 10.0),
               Observable.VWY: (0.0, 10.0)}


@dataclass(frozen=True)
class NoiseModel:
    """Standard deviations of eq. 28 (m for positions, m/s for speeds)."""

    name: str
    sigma_x: float
    sigma_y: float
    sigma_z: float
    sigma_vgx: float
    sigma_vgy: float
    sigma_vz: float
    sigma_vwx: float
    sigma_vwy: float

    @property
    def sigmas(self) -> np.ndarray:
        """σ of the eight observables, in the order of :data:`OBSERVABLES`."""
        return np.array([self.sigma_x, self.sigma_y, self.sigma_z, self.sigma_vgx,
                         self.sigma_vgy, self.sigma_vz, self.sigma_vwx, self.sigma_vwy])

    @property
    def covariance(self) -> np.ndarray:
        """Σ_n, eq. 28 / 38 (8×8 diagonal)."""
        return np.diag(self.sigmas ** 2)


def _model(name: str, s: float, z: float, vg: float, vz: float, vw: float) -> NoiseModel:
    return NoiseModel(name, s, s, z, vg, vg, vz, vw, vw)


NOISE_MODELS: dict[str, NoiseModel] = {  # eq. 28
    "n1": _model("n1", 1.5, 2.0, 0.15, 0.23, 0.25),
    "n2": _model("n2", 5.0, 7.5, 0.5, 0.76, 0.75),
    "n3": _model("n3", 15.0, 22.5, 1.5, 2.28, 2.25),
    "n4": _model("n4", 48.0, 68.0, 5.0, 7.62, 7.5),
}
TABLE_III = {"n1": (11, 4), "n2": (10, 3), "n3": (9, 2), "n4": (8, 1)}  # NACp, NACv
DEFAULT_WHEN_UNKNOWN = "n3"


def level_from_nacp(nacp: float) -> int:
    """1..4: the model whose NACp (Table III) is nearest, NACp ≤ 8 → 4."""
    return int(np.clip(12 - int(nacp), 1, 4))


def level_from_nacv(nacv: float) -> int:
    """1..4: the model whose NACv (Table III) is nearest, NACv ≤ 1 → 4."""
    return int(np.clip(5 - int(nacv), 1, 4))


def auto_noise_name(nacp: float | None, nacv: float | None) -> str:
    """The `auto` rule of the module docstring; None or NaN means not known."""
    levels = []
    if nacp is not None and np.isfinite(nacp):
        levels.append(level_from_nacp(nacp))
    if nacv is not None and np.isfinite(nacv):
        levels.append(level_from_nacv(nacv))
    if not levels:
        return DEFAULT_WHEN_UNKNOWN
    return f"n{max(levels)}"


def summarise_category(values: np.ndarray) -> float | None:
    """Median of the finite values, rounded down; None when there are none."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.floor(np.median(v))) if v.size else None


def noise_model(name: str, nacp: float | None = None, nacv: float | None = None) -> NoiseModel:
    """``n1``..``n4`` or ``auto`` (then from ``nacp``/``nacv``); else ParameterError."""
    key = str(name).strip().lower()
    if key == "auto":
        key = auto_noise_name(nacp, nacv)
    if key not in NOISE_MODELS:
        raise ParameterError(f"unknown noise model '{name}'; choose auto, "
                             + ", ".join(NOISE_MODELS))
    return NOISE_MODELS[key]
