"""A/B compare: pin the current settings as A, change the controls (B), see both runs overlaid.

A is a frozen copy of the session's wind estimate and mass settings at the moment of the pin;
B follows the controls. Both mass runs are made here, in one background thread, with the same
seed (A's) on the same segment, so the difference between A and B is the settings' alone; the
particle filter is not rerun for a side whose settings (and, for a target that takes its wind
from the profile, wind settings) are unchanged.

Shown: the profiles of A and B at the current time with their ±2σ bands, the 5-minute running
NIS/m of both, mass and η with ±2σ bands, the ESS and the running log evidence of both, and a
table of their scores (wind log-likelihood, NIS/m and share inside 95 % per filter; mass, η,
final ESS, log evidence and predictive coverage), the better of each "higher is better" score
in bold. Reads only core results (``WindEstimate``, ``core.mass.estimate.MassEstimate``).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser.uplot as up

from core.mass import MISFIT_INSIDE, MassEstimate
from core.wind import WindEstimate, WindSettings
from viz_app.shared.consistency_figures import innovations_of
from viz_app.shared.uplots import add_uplot
from viz_app.tabs.compare.plots import mass_columns, nis_columns, profile_figure

log = logging.getLogger("viz_app")

AXES = (up.Axis(label="t (s)"), up.Axis(size=62))  # room for "−3,000" and "60.5"
# runs the mass filter: (settings, wind estimate, progress(k, total)) -> MassEstimate
MassRunner = Callable[[dict, WindEstimate | None, Callable[[int, int], None]], MassEstimate]


class _Superseded(Exception):
    """A newer request (or closing the tab) made the running mass run useless."""


@dataclass
class Side:
    """One side of the comparison: its settings and what the core computed for them."""

    label: str
    wind_settings: WindSettings
    wind: WindEstimate | None
    mass_settings: dict | None
    mass: MassEstimate | None = None  # once run
    mass_key: tuple | None = None
    mass_error: str = ""
    extra: dict = field(default_factory=dict)


def mass_key(settings: dict | None, wind_settings: WindSettings, uses_profile: bool
             ) -> tuple | None:
    """What a mass run depends on: its settings, and the wind settings if it reads the profile."""
    if settings is None:
        return None
    return (tuple(sorted(settings.items())), wind_settings if uses_profile else None)


def _fmt(v: float | None, spec: str) -> str:
    return "–" if v is None or not np.isfinite(v) else format(v, spec)


def _mass_label(m: dict | None) -> str:
    if m is None:
        return "–"
    parts = []
    if m.get("target"):  # the Mass tab's target and type
        parts.append(f"{m['target']} ({m['aircraft']})" if m.get("aircraft") else m["target"])
    parts.append(str(m.get("noise_model", "auto")))
    if "particles" in m:
        parts.append(f"{int(m['particles']):,} particles")
    parts += [str(m[k]) for k in ("kernel", "resampling") if k in m]
    return ", ".join(parts)


def score_rows(a: Side, b: Side) -> list[tuple[str, str, str, bool | None]]:
    """(name, A, B, A better?) rows of the table; the last is None where no side is better."""
    rows: list[tuple[str, str, str, bool | None]] = []

    def add(name: str, va: float | None, vb: float | None, spec: str,
            higher_better: bool = False) -> None:
        better = None
        if higher_better and va is not None and vb is not None and va != vb:
            better = va > vb
        rows.append((name, _fmt(va, spec), _fmt(vb, spec), better))

    def text(name: str, va: str, vb: str) -> None:
        rows.append((name, va, vb, None))

    wa, wb = (f"R_alt {w.r_alt:g}, α {w.alpha:g}, Q {w.q:g}, {w.bin_ft:g} ft"
              for w in (a.wind_settings, b.wind_settings))
    text("wind settings", wa, wb)
    inn = [innovations_of(s.wind) for s in (a, b)]
    ll = [sum(float(np.sum(i.log_lik)) for i in x.values()) if x else None for x in inn]
    add("wind log-likelihood", ll[0], ll[1], ",.1f", higher_better=True)
    for name in (inn[0] or inn[1]):
        sa, sb = (x[name].summary() if name in x else None for x in inn)
        add(f"{name} NIS/m (≈ 1)", sa and sa.nis_mean, sb and sb.nis_mean, ".2f")
        add(f"{name} inside 95 %", sa and 100 * sa.nis_inside_95,
            sb and 100 * sb.nis_inside_95, ".0f")
    ms = [s.mass_settings for s in (a, b)]
    if ms[0] is not None or ms[1] is not None:
        text("mass settings", _mass_label(ms[0]), _mass_label(ms[1]))
        runs = [s.mass for s in (a, b)]
        get = lambda r, f: None if r is None else getattr(r, f)  # noqa: E731
        na, nb = (r.noise_model if r else "–" for r in runs)
        text("noise model run", na, nb)
        add("mass (kg)", get(runs[0], "mass_kg"), get(runs[1], "mass_kg"), ",.0f")
        add("mass σ (kg)", get(runs[0], "mass_std_kg"), get(runs[1], "mass_std_kg"), ",.0f")
        add("η", get(runs[0], "eta"), get(runs[1], "eta"), ".3f")
        add("η σ", get(runs[0], "eta_std"), get(runs[1], "eta_std"), ".3f")
        ess = [None if r is None else float(r.history["ess"][-1]) for r in runs]
        add("final ESS", ess[0], ess[1], ",.0f")
        add("log evidence", get(runs[0], "log_evidence"), get(runs[1], "log_evidence"), ",.1f",
            higher_better=True)
        cov = [None if r is None or r.predictive_inside_95 is None
               else 100 * r.predictive_inside_95 for r in runs]
        add("inside predictive 95 %", cov[0], cov[1], ".0f")
        text("fits its data", *(_fit_words(r) for r in runs))
    return rows


def _fit_words(run: MassEstimate | None) -> str:
    """Whether a run's model fits its data (core.mass.misfit) or its cloud collapsed."""
    if run is None:
        return "–"
    if run.collapsed:
        return "no: collapsed cloud"
    return f"no: under {100 * MISFIT_INSIDE:.0f} % inside" if run.misfits else "yes"


def table_markdown(a: Side, b: Side, note: str = "") -> str:
    lines = ["| score | A (pinned) | B (controls) |", "|---|---|---|"]
    for name, va, vb, better in score_rows(a, b):
        if better is True:
            va = f"**{va}**"
        elif better is False:
            vb = f"**{vb}**"
        lines.append(f"| {name} | {va} | {vb} |")
    return "\n".join(lines) + (f"\n\n{note}" if note else "")


class ComparePanel:
    """The Compare tab's widgets and the A/B mass runs (module docstring)."""

    def __init__(self, gui: Any, run_mass: MassRunner | None = None) -> None:
        self.gui, self.run_mass = gui, run_mass
        self._lock = threading.RLock()
        self.a: Side | None = None
        self.b: Side | None = None
        self.t_now: float | None = None
        self.generation = 0
        self.worker: threading.Thread | None = None
        self.revision = 0  # bumped on every redraw of the overlays (tests read it)
        self.intro = gui.add_markdown(
            "Pin the current settings as **A**, then change the controls of the Wind and Mass "
            "tabs (**B**): both runs are overlaid here, on the same data with the same seed.")
        self.pin = gui.add_button("Pin current as A", hint="Freeze the current wind estimate "
                                  "and mass settings as A")
        self.clear = gui.add_button("Clear A", disabled=True)
        self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.table = gui.add_markdown("*Nothing pinned yet.*")
        self.profiles = gui.add_plotly(go.Figure(), aspect=1.0, config={"displayModeBar": False})
        self.nis = add_uplot(gui, (np.zeros(2), np.zeros(2)),
                                 (up.Series(label="min"), up.Series(label="NIS/m")),
                                 title="NIS/m, 5-minute running mean: A dashed, B solid",
                                 scales={"x": up.Scale(time=False), "y": up.Scale(distr=3)},
                                 axes=(up.Axis(label="minutes"), up.Axis(size=62)),
                                 aspect=1.8)
        z = (np.zeros(1), np.zeros(1))
        s0 = (up.Series(label="t (s)"), up.Series(label="–"))
        common = dict(scales={"x": up.Scale(time=False)}, axes=AXES, aspect=1.8)
        self.mass = add_uplot(gui, z, s0, title="Mass m (t) ±2σ: A dashed, B solid", **common)
        self.eta = add_uplot(gui, z, s0, title="Thrust setting η ±2σ: A and B", **common)
        self.ess = add_uplot(gui, z, s0, title="Effective sample size: A and B", **common)
        self.evidence = add_uplot(gui, z, s0, title="Log evidence log p̂(y₁:ₜ | y₀): A and B",
                                      **common)
        self.plots = (self.profiles, self.nis, self.mass, self.eta, self.ess, self.evidence)
        self._show_plots(False)  # no empty axes before anything is pinned

    def _show_plots(self, shown: bool) -> None:
        for p in self.plots:
            p.visible = shown

    # --- actions ----------------------------------------------------------------------------

    def pin_a(self, wind: WindEstimate | None, wind_settings: WindSettings,
              mass_settings: dict | None) -> None:
        """A := the current settings and wind estimate; its mass run starts in the background."""
        with self._lock:
            old_b = self.b
            self.a = Side("A", wind_settings, wind, dict(mass_settings) if mass_settings
                          else None)
            if old_b is not None and old_b.mass is not None and \
                    old_b.mass_key == self._key(self.a, old_b.mass):
                self.a.mass, self.a.mass_key = old_b.mass, old_b.mass_key  # the same run
            self.clear.disabled = False
            self.pin.label = "Pin current as A (again)"
            self._show_plots(True)
        self.set_b(wind, wind_settings, mass_settings)

    def clear_a(self) -> None:
        with self._lock:
            self.a = None
            self.generation += 1
            self.clear.disabled = True
            self.pin.label = "Pin current as A"
            self.progress.visible = False
            self.table.content = "*Nothing pinned yet.*"
            self._show_plots(False)

    def set_b(self, wind: WindEstimate | None, wind_settings: WindSettings,
              mass_settings: dict | None) -> None:
        """B := the controls now (called after every rerun); redraws and reruns what changed."""
        with self._lock:
            if self.a is None:
                return
            old = self.b
            self.b = Side("B", wind_settings, wind, self._seeded(mass_settings))
            if old is not None and old.mass is not None and \
                    old.mass_key == self._key(self.b, old.mass):
                self.b.mass, self.b.mass_key = old.mass, old.mass_key
            self.redraw()
            self._start_mass_runs()

    def show_time(self, t: float) -> None:
        """Follow the session's time (the profiles are drawn at it)."""
        with self._lock:
            self.t_now = t
            if self.a is not None and self.b is not None:
                self.profiles.figure = profile_figure([self.a, self.b], t)

    # --- mass runs --------------------------------------------------------------------------

    def _seeded(self, settings: dict | None) -> dict | None:
        """B's mass settings with A's seed: same seed and data for both."""
        if settings is None:
            return None
        out = dict(settings)
        if self.a is not None and self.a.mass_settings is not None:
            out["seed"] = self.a.mass_settings["seed"]
        return out

    @staticmethod
    def _key(side: Side, result: Any) -> tuple | None:
        uses = result is not None and "wind profile" in str(getattr(result, "wind_source", ""))
        return mass_key(side.mass_settings, side.wind_settings, uses)

    def _start_mass_runs(self) -> None:
        if self.run_mass is None:
            return
        todo: list[Side] = []  # one run per distinct setting: B = A right after the pin
        for s in (self.a, self.b):
            if s is None or s.mass_settings is None:
                continue
            if s.mass is not None and s.mass_key == self._key(s, s.mass):
                continue
            if all(t.mass_settings != s.mass_settings or t.wind_settings != s.wind_settings
                   for t in todo):
                todo.append(s)
        if not todo:
            self.progress.visible = False
            return
        self.generation += 1
        gen = self.generation
        self.progress.value, self.progress.visible = 0.0, True
        self.worker = threading.Thread(target=self._mass_worker, args=(gen, todo), daemon=True,
                                       name=f"compare-{gen}")
        self.worker.start()

    def _mass_worker(self, gen: int, todo: list[Side]) -> None:
        for n, side in enumerate(todo):
            def progress(k: int, total: int, n: int = n) -> None:
                if gen != self.generation:
                    raise _Superseded
                self.progress.value = 100.0 * (n + k / max(total, 1)) / len(todo)

            try:
                result = self.run_mass(dict(side.mass_settings or {}), side.wind, progress)
                error = ""
            except _Superseded:
                return
            except Exception as exc:  # one line in the table; the server goes on
                log.warning("compare mass run failed: %s", exc)
                result, error = None, str(exc)
            with self._lock:
                if gen != self.generation:
                    return
                key = self._key(side, result)
                for s in (self.a, self.b):
                    if s is not None and s.mass_settings == side.mass_settings and \
                            self._key(s, result) == key:
                        s.mass, s.mass_error, s.mass_key = result, error, key
                self.redraw()
        with self._lock:
            if gen == self.generation:
                self.progress.visible = False

    def stop(self) -> None:
        """Abandon any running mass run (the tab closes)."""
        with self._lock:
            self.generation += 1

    def wait(self, timeout: float = 60.0) -> bool:
        """Wait for the background mass runs (tests); True when none is left running."""
        th = self.worker
        if th is not None:
            th.join(timeout)
        return th is None or not th.is_alive()

    # --- drawing ----------------------------------------------------------------------------

    def redraw(self) -> None:
        with self._lock:
            if self.a is None or self.b is None:
                return
            sides = [self.a, self.b]
            notes = [f"{s.label}: mass filter not run: {s.mass_error}" for s in sides
                     if s.mass_error]
            if self.a.mass_settings is not None:
                notes.append(f"Both mass runs use seed {self.a.mass_settings['seed']} (A's).")
            self.table.content = table_markdown(self.a, self.b, " ".join(notes))
            t = self.t_now if self.t_now is not None else (
                self.b.wind.t0 + self.b.wind.n_steps - 1 if self.b.wind is not None else 0.0)
            self.profiles.figure = profile_figure(sides, t)
            data, series = nis_columns(sides)
            self.nis.series, self.nis.data = series, data
            for plot, key, std, scale in ((self.mass, "mass_kg", "mass_std_kg", 1e-3),
                                          (self.eta, "eta", "eta_std", 1.0),
                                          (self.ess, "ess", None, 1.0),
                                          (self.evidence, "log_evidence", None, 1.0)):
                data, series, bands = mass_columns(sides, key, std, scale)
                plot.series, plot.bands, plot.data = series, bands, data
            self.revision += 1


__all__ = ["ComparePanel", "Side", "mass_key", "profile_figure", "score_rows",
           "table_markdown"]
