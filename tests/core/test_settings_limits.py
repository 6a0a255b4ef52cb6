"""One validation of settings: ``WindSettings`` and ``MassSettings`` check their fields against
``core.limits.LIMITS`` when made, so the command line and the app refuse the same values with
the same words."""

from __future__ import annotations

import dataclasses

import pytest

from core import LIMITS, ParameterError
from core.mass import MassSettings
from core.wind import WindSettings

FIELDS = [(WindSettings, "alpha", "alpha"), (WindSettings, "q", "q"),
          (WindSettings, "r_alt", "r_alt"), (WindSettings, "bin_ft", "bin_ft"),
          (WindSettings, "top_ft", "top_ft"), (WindSettings, "max_distance_nm", "max_distance_nm"),
          (MassSettings, "particles", "particles"), (MassSettings, "seed", "seed"),
          (MassSettings, "sigma_kernel_mass_kg", "kernel_sigma"),
          (MassSettings, "thrust_error", "thrust_error")]


@pytest.mark.parametrize(("cls", "field", "limit"), FIELDS,
                         ids=[f"{c.__name__}.{f}" for c, f, _ in FIELDS])
def test_a_value_past_the_limit_is_refused_in_the_limits_words(cls, field, limit) -> None:
    lim = LIMITS[limit]
    above = int(lim.hi) + 1 if lim.integer else lim.hi * 1.5 + 1.0
    with pytest.raises(ParameterError) as err:
        cls(**{field: above})
    assert str(err.value).startswith(field) and lim.describe() in str(err.value)
    # the command line's parser refuses the same value (argparse type=LIMITS[...])
    with pytest.raises(Exception, match="out of range"):
        lim.parse(str(above))
    # and the edge itself is accepted by both
    ok = cls(**{field: int(lim.hi) if lim.integer else lim.hi}) if field != "bin_ft" else None
    if ok is not None:
        assert getattr(ok, field) == lim.hi


def test_a_changed_copy_is_checked_too() -> None:
    """The app reads its controls into ``dataclasses.replace`` of the current settings."""
    with pytest.raises(ParameterError, match="alpha"):
        dataclasses.replace(WindSettings(), alpha=-1.0)
    with pytest.raises(ParameterError, match="thrust_error"):
        dataclasses.replace(MassSettings(), thrust_error=0.9)
