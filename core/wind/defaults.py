"""Noise defaults by kind of report: the loader knows whether a wind was reported or derived.

Two kinds of wind report reach the filter (``WindObservations.derived``), with errors of
different size and shape, so one R cannot suit both:

* **reported** (AMDAR-style: the aircraft's FMS sends its wind): white noise of about 1.5 m/s
  ("3 kts, representing the average FMS noise", paper IV.B), so R_alt = 1.5² = 2.25 (m/s)².
  α 0.1 and Q 0.003 give the profile closest to the known truth on simulated AMDAR-style
  reports: the terminal-area scenario's hours and the filter's own model with α 0.2, Q 0.004
  (``python -m scripts.evaluate_wind_defaults``: within 1.08× of a filter given the true
  noise, where the Mode-S defaults are 1.3–1.7× from it). Direction scale 16 (deg per m/s)²:
  1.5 m/s across a 14 m/s wind is 6° (it scales every variance of the direction filter alike,
  so it sets the direction's ±2σ and NIS, not its estimate).
* **derived** (Mode-S: ground vector minus air vector): the errors of an aircraft's heading and
  airspeed last for its track, and R_alt 25, α 0.5 (the paper's value), Q 0.001 (direction
  scale 36: 1 m/s across a 10 m/s wind is 5.7°) are the
  settings that predicted aircraft left out of the profile best on the Schiphol hour
  (``viz-app score``, splits 0–2; see docs/models/wind.md).

A file's kind is its reports' majority; the settings a user gives are kept, only the ones left
at their defaults follow the kind.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from core.wind.observations import WindObservations

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

    Settings = TypeVar("Settings", bound=DataclassInstance)  # core.wind.estimate.WindSettings

NOISE_FIELDS = ("r_alt", "alpha", "q", "direction_scale")
_WORDS = {"r_alt": ("R_alt", "(m/s)²"), "alpha": ("α", "(m/s)²/NM"), "q": ("Q", "(m/s)²/s"),
          "direction_scale": ("direction scale", "")}


def setting_words(name: str, value: float) -> str:
    """``R_alt 25 (m/s)²``: one of ``NOISE_FIELDS`` with its value and unit."""
    label, unit = _WORDS[name]
    return f"{label} {value:g}" + (f" {unit}" if unit else "")


@dataclass(frozen=True)
class KindDefaults:
    """The noise defaults of one kind of report and where they come from."""

    kind: str
    label: str
    r_alt: float
    alpha: float
    q: float
    direction_scale: float  # (deg per m/s)²: the direction filter's variances / speed's
    source: str

    def line(self, used: Sequence[str] = NOISE_FIELDS) -> str:
        """The defaults in ``used`` (``NOISE_FIELDS`` names) in words, with their source."""
        return (f"defaults for {self.label}: "
                + ", ".join(setting_words(n, getattr(self, n)) for n in NOISE_FIELDS if n in used)
                + f" ({self.source})")

    def settings(self) -> dict[str, float]:
        """R_alt, α, Q and the direction scale by their :class:`WindSettings` names."""
        return {name: getattr(self, name) for name in NOISE_FIELDS}

    def to_json(self) -> dict[str, object]:
        return {"kind": self.kind, "r_alt": self.r_alt, "alpha": self.alpha, "q": self.q,
                "direction_scale": self.direction_scale, "source": self.source}


DEFAULTS = {
    "derived": KindDefaults("derived", "Mode-S-derived winds", 25.0, 0.5, 0.001, 36.0,
                            "best held-out score on the Schiphol hour"),
    "reported": KindDefaults("reported", "reported (AMDAR-style) winds", 2.25, 0.1, 0.003, 16.0,
                             "R_alt: 1.5 m/s FMS noise, paper IV.B; α, Q: simulated reports"),
}


def report_kind(obs: WindObservations) -> str:
    """``"derived"`` when most reports are ground minus air vectors (or there are none),
    else ``"reported"``."""
    if len(obs) == 0:
        return "derived"
    return "derived" if float(np.mean(obs.derived)) >= 0.5 else "reported"


def defaults_for(obs: WindObservations) -> KindDefaults:
    return DEFAULTS[report_kind(obs)]


def with_kind_defaults(settings: Settings, obs: WindObservations,
                       given: frozenset[str] = frozenset()) -> Settings:
    """``settings`` with R_alt, α and Q of the reports' kind, except those named in ``given``."""
    return replace(settings, **{name: v for name, v in defaults_for(obs).settings().items()
                                if name not in given})
