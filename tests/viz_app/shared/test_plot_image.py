"""The Screenshot's picture reads: no text past its cell or the picture's edge, no legend over
a plot's curves, no empty sky above the scene."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, tab, wait_for
from viz_app.server.serve import build_app
from viz_app.shared.plot_image import COLUMNS, compose_figure, trim_sky


def test_trim_sky_cuts_the_rows_of_one_colour_only() -> None:
    scene = np.full((100, 40, 3), 255, np.uint8)
    scene[30:70, 5:9] = (10, 20, 30)  # the drawn part
    trimmed = trim_sky(scene)
    assert trimmed.shape == (40, 40, 3) and (trimmed[0, 5:9] == (10, 20, 30)).all()
    blank = np.zeros((10, 10, 3), np.uint8)
    assert trim_sky(blank) is blank


def test_every_text_stays_in_its_cell_and_no_legend_covers_a_plot() -> None:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=2000))
    try:
        with tab(app) as s:
            wait_for(lambda: s.mass.runner.done, 120)
            scene = np.full((300, 900, 3), 255, np.uint8)
            scene[100:200, 100:800] = 90
            fig = compose_figure(scene, s.plots(), header="sample.csv")
    finally:
        app.stop()
    canvas = FigureCanvasAgg(fig)  # the backend savefig uses for a PNG
    canvas.draw()  # lays the texts out
    renderer = canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    cell = width / COLUMNS
    for t in fig.texts:
        box = t.get_window_extent(renderer)
        assert box.x0 >= -1 and box.x1 <= width + 1 and box.y0 >= -1 and box.y1 <= height + 1, \
            f"{t.get_text()!r} leaves the picture"
        if t.get_ha() == "center" and "\n" not in t.get_text()[:1]:
            column = int(t.get_position()[0] * COLUMNS)
            assert box.x0 >= column * cell - 1 and box.x1 <= (column + 1) * cell + 1, \
                f"{t.get_text()!r} leaves its cell"
    axes_boxes = [ax.get_window_extent(renderer) for ax in fig.axes if ax.get_visible()]
    legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends, "the plots' legends are drawn"
    for leg in legends:
        lb = leg.get_window_extent(renderer)
        for ab in axes_boxes:
            overlap = min(lb.x1, ab.x1) - max(lb.x0, ab.x0), min(lb.y1, ab.y1) - max(lb.y0, ab.y0)
            assert min(overlap) <= 0, "a legend covers a plot"
