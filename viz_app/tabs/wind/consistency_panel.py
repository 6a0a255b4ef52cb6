"""The Wind tab's consistency folder: NIS/m per second with its 95 % χ² band, the running numbers,
the Tune-from-data button with its progress and the likelihood surface of the fit
(figures and numbers: ``viz_app/shared/consistency_figures.py``)."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser.uplot as up

from viz_app.shared.consistency_figures import BAND, COLOURS, consistency_markdown, nis_series
from viz_app.shared.uplots import LEGEND, add_uplot


class WindConsistencyPanel:
    """NIS plot, running numbers, Tune button and likelihood surface (module docstring)."""

    def __init__(self, gui: Any) -> None:
        self.gui = gui
        self._lock = threading.Lock()
        self._names: tuple[str, ...] = ()
        self.numbers = gui.add_markdown("*Consistency: no wind estimate yet.*")
        self.nis = add_uplot(gui, (np.zeros(2),) * 4,
            (up.Series(label="min"), up.Series(label="95 % low"), up.Series(label="95 % high"),
             up.Series(label="NIS/m")),
            title="NIS/m per second and its 95 % χ² band", aspect=1.4)
        self.tune = gui.add_button("Tune from data", hint="Fit R_alt, α and Q to this file (Mode-S "
                                   "winds: the leave-aircraft-out score; reported winds: the "
                                   "likelihood); the sliders move there if the fit predicts "
                                   "aircraft left out of the profile better")
        self.tune_progress = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.tune_status = gui.add_markdown("")
        self.surface = gui.add_plotly(go.Figure(), aspect=1.2, config={"displayModeBar": False},
                                      visible=False)
        self.revision = 0

    def set_estimate(self, est: Any, t_now: float | None = None) -> None:
        """Redraw the NIS plot for a new estimate, and the numbers."""
        with self._lock:
            data = nis_series(est)
            if data is None:
                self.nis.data = (np.zeros(2),) * 4
                self.numbers.content = consistency_markdown(est, t_now)
                return
            names = tuple(n for n in ("speed", "direction", "east", "north") if n in data)
            if names != self._names:
                self._names = names
                series = [up.Series(label="min"),
                          up.Series(label="95 % low", stroke="rgba(44,160,44,0.7)", width=1),
                          up.Series(label="95 % high", stroke="rgba(44,160,44,0.7)", width=1)]
                for name in names:
                    c = COLOURS[name]
                    series.append(up.Series(label=f"{name} NIS/m", stroke=c, width=0,
                                            points=up.Series_Points(show=True, size=3, fill=c)))
                for name in names:
                    series.append(up.Series(label=f"{name}, 5-min mean", stroke=COLOURS[name],
                                            width=2))
                series.append(up.Series(label="NIS/m = 1", stroke="#444444", width=1,
                                        dash=(4.0, 4.0)))
                self.nis.series = tuple(series)
                self.nis.bands = (up.Band(series=(2, 1), fill=BAND),)
                self.nis.axes = (up.Axis(label="minutes"),
                                 up.Axis(label="NIS / m (log)", size=55))
                self.nis.legend = LEGEND
                # the legend keys the series: a title that fits the panel
                self.nis.title = "NIS/m per second, 5-min mean, 95 % χ² band"
            # the x range from the data, not uPlot's own: after a fit, drawn while the progress
            # bar and the surface came and went, uPlot's range ran to 8·10⁷ minutes (1366×768)
            self.nis.scales = {"x": up.Scale(time=False, range=(0.0, max(float(data["min"][-1]),
                                                                         1.0 / 60.0))),
                               "y": up.Scale(distr=3)}
            cols = [data["min"], data["lower"], data["upper"]]
            cols += [data[n] for n in names] + [data[f"{n}_running"] for n in names]
            cols.append(np.ones_like(data["min"]))
            self.nis.data = tuple(cols)
            self.numbers.content = consistency_markdown(est, t_now)
            self.revision += 1

    def show_time(self, est: Any, t_now: float) -> None:
        """Only the numbers (their 5-minute window follows the time)."""
        with self._lock:
            self.numbers.content = consistency_markdown(est, t_now)

    def tuning(self, fraction: float | None, text: str) -> None:
        """Progress of a running fit (``fraction`` None: finished) and its status line."""
        with self._lock:
            self.tune_progress.visible = fraction is not None
            self.tune_progress.value = 100.0 * float(fraction or 0.0)
            self.tune.disabled = fraction is not None
            self.tune_status.content = text

    def show_surface(self, fig: go.Figure) -> None:
        with self._lock:
            self.surface.figure = fig
            self.surface.visible = True
