"""The Mass tab's choices: the target aircraft and its type, picked in the app.

A file without a typecode (the Schiphol hour, most Mode-S captures) leaves the particle filter
without performance data; the "Aircraft type" dropdown offers openap's types
(:func:`core.mass.usable_types`: those with the mass limits, wing and drag polar the filter
needs), the "Target aircraft" dropdown every aircraft of the file
(icao24 and callsign). Picking either hands the pair to the tab, which reruns the filter.
"""

from __future__ import annotations

from collections.abc import Callable

import viser

from core import Flight
from core.mass import file_type, usable_types
from viz_app.shared.guard import Guard

NO_TYPE = "(pick a type)"
NO_TARGET = "(pick an aircraft)"


_LABELS: dict[int, tuple[Flight, dict[str, str]]] = {}


def aircraft_labels(flight: Flight) -> dict[str, str]:
    """icao24 → "icao24 CALLSIGN TYPE" for every aircraft of the file (once per file)."""
    hit = _LABELS.get(id(flight))
    if hit is not None and hit[0] is flight:
        return hit[1]
    frame = flight.frame
    out = {}
    cols = [c for c in ("callsign", "typecode") if c in frame.columns]
    first = frame.groupby("icao24")[cols].first() if cols else None
    for icao in flight.aircraft:
        parts = [icao]
        if first is not None and icao in first.index:
            row = first.loc[icao]
            parts += [str(row[c]).strip() for c in cols if isinstance(row[c], str) and row[c]]
        out[icao] = " ".join(parts)
    if len(_LABELS) > 8:
        _LABELS.clear()
    _LABELS[id(flight)] = (flight, out)
    return out


def initial_type(flight: Flight, target: str | None, override: str | None) -> str | None:
    """The type the filter starts with: the user's ``--aircraft``, else the file's, if openap
    knows it; None: the user must pick one."""
    code = override or (file_type(flight, target) if target else None)
    return code.upper() if code and code.upper() in usable_types() else None


class MassChoice:
    """The two dropdowns; ``on_choose(target, aircraft)`` runs when the user changes one."""

    def __init__(self, flight: Flight, gui: viser.GuiApi, guard: Guard, target: str | None,
                 aircraft: str | None, on_choose: Callable[[str | None, str | None], None]
                 ) -> None:
        self.flight, self._on_choose = flight, on_choose
        self._target = target  # the target last handed on (a new one brings its own type)
        labels = aircraft_labels(flight)
        self._by_label = {v: k for k, v in labels.items()}
        options = (NO_TARGET, *labels.values())
        self.target = gui.add_dropdown(
            "Target aircraft", options,
            initial_value=labels.get(target, NO_TARGET) if target else NO_TARGET,
            hint="The aircraft whose mass and thrust the particle filter estimates (or click "
                 "an aircraft in the 3-D scene)")
        types = (NO_TYPE, *usable_types())
        self.aircraft = gui.add_dropdown(
            "Aircraft type", types, initial_value=aircraft if aircraft in types else NO_TYPE,
            hint="openap's performance model of this type (OEW, MTOW, thrust, drag)")
        self.target.on_update(guard.callback(self.changed))
        self.aircraft.on_update(guard.callback(self.changed))

    def read(self) -> tuple[str | None, str | None]:
        """(icao24, type) of the dropdowns; ValueError for a value not among their choices."""
        t, a = str(self.target.value), str(self.aircraft.value)
        if t not in self.target.options or a not in self.aircraft.options:
            raise ValueError(f"target {t!r} / type {a!r} is not among the choices")
        return self._by_label.get(t), (None if a == NO_TYPE else a)

    def changed(self) -> None:
        target, aircraft = self.read()
        if target is not None and target != self._target:
            # a new target brings its own type from the file, or none: the user picks it
            self._target = target
            want = initial_type(self.flight, target, None) or NO_TYPE
            if self.aircraft.value != want:
                self.aircraft.value = want  # runs changed() again, under the guard's lock
                return
            aircraft = None if want == NO_TYPE else want
        self._target = target
        self._on_choose(target, aircraft)

    def label(self, icao24: str) -> str | None:
        """The target dropdown's choice of ``icao24`` (None: not an aircraft of the file)."""
        return aircraft_labels(self.flight).get(icao24)

    def show(self, target: str | None, aircraft: str | None) -> None:
        """Put the dropdowns to a pair (call inside Guard.writing)."""
        labels = aircraft_labels(self.flight)
        self._target = target
        self.target.value = labels.get(target, NO_TARGET) if target else NO_TARGET
        self.aircraft.value = aircraft if aircraft in self.aircraft.options else NO_TYPE
