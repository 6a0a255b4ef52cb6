"""MassSettings: the one copy of the mass filter's defaults, checked when made."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from core.errors import ParameterError
from core.mass.filter import FilterParams
from core.mass.noise import NOISE_MODELS
from core.mass.performance import performance
from core.mass.settings import KERNELS, MassSettings

B737 = performance("B737")
SHARED = ("particles", "resampling", "sigma_kernel_mass_kg", "sigma_kernel_eta",
          "sigma_kernel_psi_deg", "display_max", "resample_below", "kernel", "liu_west_delta")


def test_defaults_are_the_projects() -> None:
    s = MassSettings()
    assert (s.noise_model, s.resampling, s.seed, s.kernel) == ("auto", "residual", 0, "liu-west")
    assert s.sigma_kernel_mass_kg is None and s.resample_below == 1.0
    assert set(KERNELS) == {"paper", "liu-west"}


def test_filter_params_defaults_agree_with_the_settings() -> None:
    params = FilterParams(perf=B737, noise=NOISE_MODELS["n2"])
    for name in SHARED:
        assert getattr(params, name) == getattr(MassSettings(), name), name


def test_from_settings_carries_every_shared_field() -> None:
    s = MassSettings(particles=1234, resampling="systematic", sigma_kernel_mass_kg=250.0,
                     sigma_kernel_eta=0.001, sigma_kernel_psi_deg=0.5, display_max=77,
                     resample_below=0.5, kernel="paper", liu_west_delta=0.9)
    params = FilterParams.from_settings(s, B737, NOISE_MODELS["n1"])
    for name in SHARED:
        assert getattr(params, name) == getattr(s, name), name
    assert params.kernel_m == 250.0
    # None: the paper's 0.004 (MTOW − OEW), eq. 40
    default = FilterParams.from_settings(MassSettings(), B737, NOISE_MODELS["n1"])
    assert default.kernel_m == pytest.approx(0.004 * (B737.mtow_kg - B737.oew_kg))


def test_settings_are_frozen_and_replaced() -> None:
    s = MassSettings()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.seed = 3  # type: ignore[misc]
    assert dataclasses.replace(s, seed=3).seed == 3 and s.seed == 0


@pytest.mark.parametrize(("change", "needle"), [
    ({"noise_model": "n5"}, "unknown noise model 'n5'; known: auto, n1"),
    ({"resampling": "magic"}, "unknown resampling 'magic'"),
    ({"kernel": "gauss"}, "unknown kernel 'gauss'; known: paper, liu-west"),
    ({"particles": 1}, "particles must be at least 2, got 1"),
    ({"particles": 2.5}, "particles must be a whole number"),
    ({"particles": True}, "particles must be a whole number"),
    ({"seed": -1}, "seed must be at least 0"),
    ({"sigma_kernel_mass_kg": 0.0}, "sigma_kernel_mass_kg must be a positive number"),
    ({"sigma_kernel_mass_kg": float("nan")}, "sigma_kernel_mass_kg must be a positive"),
    ({"sigma_kernel_eta": -1e-3}, "sigma_kernel_eta must be a number ≥ 0"),
    ({"sigma_kernel_psi_deg": float("inf")}, "sigma_kernel_psi_deg must be a number ≥ 0"),
    ({"resample_below": -0.1}, "resample_below must be a number ≥ 0"),
    ({"liu_west_delta": 0.2}, "liu_west_delta must be in (1/3, 1]"),
    ({"display_max": 0}, "display_max must be at least 1"),
    ({"fit_ar": "yes"}, "fit_ar must be True or False"),
])
def test_bad_values_say_what_is_wrong(change: dict, needle: str) -> None:
    with pytest.raises(ParameterError) as info:
        MassSettings(**change)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_numpy_numbers_are_accepted() -> None:
    s = MassSettings(particles=np.int64(500), seed=np.int32(4), resample_below=np.float64(0.5))
    assert s.particles == 500 and s.seed == 4
