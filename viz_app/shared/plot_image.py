"""The panel plots drawn on the server, for the Screenshot: the 3-D scene and the plots in one PNG.

The browser's picture (``client.get_render``) holds the WebGL canvas only; the plots are
plotly figures and uPlot charts in the panel. plotly's own static export needs kaleido (a
headless Chrome), so each plot is drawn again with matplotlib from what its handle holds: the
plotly figure's traces (scatter lines, markers, filled bands, heat maps, bars) and axes, or the
uPlot chart's data, series, bands and fixed scales. What the panel shows is what is drawn; the
interaction (hover, zoom) is not, and a trace type not listed is named in the cell instead.
"""

from __future__ import annotations

import io
import re
import textwrap
from collections.abc import Sequence
from typing import Any

import matplotlib
import matplotlib.colors as mcolors
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure  # drawn without pyplot: no display, no global backend

COLUMNS = 4  # plots per row under the scene
CELL_IN = (4.0, 3.4)  # width, height of one plot (inches, at DPI)
TITLE_CHARS = 54  # of a 9-pt title in a cell's width (400 px)
DPI = 100
DASHES = {"dash": "--", "dot": ":", "dashdot": "-.", "longdash": "--", "solid": "-"}
SYMBOLS = {"circle": "o", "x": "x", "cross": "P", "diamond": "D", "square": "s",
           "triangle-up": "^", "star": "*"}
_RGBA = re.compile(r"rgba?\(([^)]*)\)")


def colour(c: Any, default: str = "#1f77b4") -> tuple[float, float, float, float]:
    """A plotly/uPlot colour (``#hex``, a CSS name, ``rgb(...)``, ``rgba(...)``) as RGBA."""
    if c is None:
        return mcolors.to_rgba(default)
    m = _RGBA.fullmatch(str(c).replace(" ", ""))
    if m:
        parts = [float(p) for p in m.group(1).split(",")]
        rgb = [min(max(p / 255.0, 0.0), 1.0) for p in parts[:3]]
        return (rgb[0], rgb[1], rgb[2], parts[3] if len(parts) > 3 else 1.0)
    try:
        return mcolors.to_rgba(str(c))
    except ValueError:
        return mcolors.to_rgba(default)


def _text(s: Any) -> str:
    """Plot text without plotly's HTML tags; ``$`` kept literal (no mathtext)."""
    t = re.sub(r"<br\s*/?>", "\n", str(s or ""))
    return re.sub(r"<[^>]+>", "", t).replace("$", r"\$")


def _fit(text: str, chars: int) -> str:
    """``text`` with each line wrapped at ``chars`` characters (a cell's width)."""
    return "\n".join(textwrap.fill(line, chars) if line else line for line in text.split("\n"))


def trim_sky(scene: np.ndarray, tol: float = 2.0) -> np.ndarray:
    """The scene picture without the rows of one colour at its top and bottom (the empty sky
    and ground a render of another aspect leaves)."""
    rgb = scene[..., :3].astype(np.int16)
    busy = np.flatnonzero(np.abs(rgb - rgb[:, :1]).max(axis=(1, 2)) > tol)
    if busy.size == 0:
        return scene
    return scene[busy[0]:busy[-1] + 1]


def _cmap(scale: Any) -> mcolors.Colormap:
    if not scale:
        return matplotlib.colormaps["viridis"]
    return mcolors.LinearSegmentedColormap.from_list(
        "plotly", [(float(p), colour(c)) for p, c in scale])


def _arr(v: Any) -> np.ndarray:
    return np.asarray([] if v is None else v, dtype=float)


# --- plotly -----------------------------------------------------------------------------------


def _axis(layout: Any, ref: str, letter: str) -> Any:
    name = f"{letter}axis" + ref[1:] if len(ref) > 1 else f"{letter}axis"
    return layout[name]


def _scatter(ax: Axes, t: Any) -> None:
    x, y = _arr(t.x), _arr(t.y)
    mode = t.mode or ("lines" if len(x) > 20 else "lines+markers")
    label = t.name if t.showlegend is not False and t.name else None
    if t.fill == "toself":
        ax.fill(x, y, color=colour(t.fillcolor), lw=0, label=label)
        return
    line = t.line
    if "lines" in mode and (line.width is None or line.width > 0):
        ax.plot(x, y, color=colour(line.color), lw=line.width or 1.5,
                ls=DASHES.get(str(line.dash or "solid"), "-"), label=label)
        label = None
    if "markers" in mode:
        mk = t.marker
        c = mk.color
        size = float(mk.size) if isinstance(mk.size, int | float) else 6.0
        style: dict[str, Any] = dict(s=size ** 2 * 0.6, label=label, linewidths=0.8,
                                     marker=SYMBOLS.get(str(mk.symbol or "circle"), "o"))
        if c is not None and not isinstance(c, str) and np.ndim(c) == 1 and len(c) == len(x):
            ax.scatter(x, y, c=_arr(c), cmap=_cmap(mk.colorscale), vmin=mk.cmin, vmax=mk.cmax,
                       **style)
        else:
            ax.scatter(x, y, color=colour(c), **style)


def _heatmap(ax: Axes, t: Any) -> None:
    z = np.asarray(t.z, dtype=float)
    x = _arr(t.x) if t.x is not None else np.arange(z.shape[1], dtype=float)
    y = _arr(t.y) if t.y is not None else np.arange(z.shape[0], dtype=float)
    ax.pcolormesh(x, y, z, cmap=_cmap(t.colorscale), shading="nearest",
                  vmin=t.zmin, vmax=t.zmax)


def _bar(ax: Axes, t: Any) -> None:
    x = list(t.x) if t.x is not None else []
    y = _arr(t.y)
    colors = t.marker.color
    c = colors if isinstance(colors, list | tuple) else colour(colors)
    label = t.name if t.showlegend is not False and t.name else None
    if t.orientation == "h":
        ax.barh([str(v) for v in list(t.y or [])], _arr(t.x), color=c, label=label)
    else:
        ax.bar([str(v) for v in x], y, color=c, label=label)


DRAWERS = {"scatter": _scatter, "scattergl": _scatter, "heatmap": _heatmap, "bar": _bar}


def draw_plotly(fig: Figure, rect: tuple[float, float, float, float], plot: Any) -> None:
    """Draw a plotly figure into ``rect`` (figure fraction: left, bottom, width, height)."""
    layout = plot.layout
    left, bottom, width, height = rect
    title = _fit(_text(layout.title.text), TITLE_CHARS)
    top = height * (0.86 - 0.06 * title.count("\n"))
    shown = [t for t in plot.data if t.showlegend is not False and t.name]
    base = 0.34 if shown else 0.20  # room for the legend under the axes
    axes: dict[tuple[str, str], Axes] = {}
    skipped: list[str] = []
    for t in plot.data:
        key = (t.xaxis or "x", t.yaxis or "y")
        if key not in axes:
            xa, ya = _axis(layout, key[0], "x"), _axis(layout, key[1], "y")
            xd = xa.domain or (0.0, 1.0)
            yd = ya.domain or (0.0, 1.0)
            ax = fig.add_axes((left + 0.16 * width + 0.80 * width * xd[0],
                               bottom + base * height + (top - base * height) * yd[0],
                               0.80 * width * (xd[1] - xd[0]),
                               (top - base * height) * (yd[1] - yd[0])))
            ax.tick_params(labelsize=7)
            for a, set_label, set_lim in ((xa, ax.set_xlabel, ax.set_xlim),
                                          (ya, ax.set_ylabel, ax.set_ylim)):
                set_label(_text(a.title.text), fontsize=8)
                if a.range is not None:
                    set_lim(*a.range)
            axes[key] = ax
        draw = DRAWERS.get(t.type or "scatter")
        if draw is None:
            skipped.append(str(t.type))
            continue
        draw(axes[key], t)
    for a in layout.annotations or ():  # subplot titles
        if a.xref == "paper" and a.text:
            fig.text(left + 0.16 * width + 0.80 * width * float(a.x or 0),
                     bottom + base * height + (top - base * height) * float(a.y or 1) + 0.002,
                     _text(a.text), ha="center", va="bottom", fontsize=7)
    fig.text(left + width / 2, bottom + height * 0.99, title, ha="center", va="top", fontsize=9)
    handles = [h for ax in axes.values() for h in ax.get_legend_handles_labels()[0]]
    if handles:
        labels = [lab for ax in axes.values() for lab in ax.get_legend_handles_labels()[1]]
        fig.legend(handles, labels, fontsize=6, loc="lower center", ncol=3, frameon=False,
                   bbox_to_anchor=(left + width / 2, bottom), bbox_transform=fig.transFigure)
    if skipped:
        fig.text(left + width / 2, bottom + 0.5 * height,
                 f"not drawn here: {', '.join(sorted(set(skipped)))}", ha="center", fontsize=7)


# --- uPlot ------------------------------------------------------------------------------------


def draw_uplot(fig: Figure, rect: tuple[float, float, float, float], plot: Any) -> None:
    """Draw a viser uPlot chart (its data, series, bands, scales, axes) into ``rect``."""
    left, bottom, width, height = rect
    labelled = [s for s in plot.series[1:] if s.get("label")]
    legend = plot.legend or {}
    keyed = legend.get("show", True) and 0 < len(labelled) <= 8
    base = 0.30 if keyed else 0.18  # room for the legend under the axes, not over the curves
    ax = fig.add_axes((left + 0.16 * width, bottom + base * height, 0.72 * width,
                       (0.84 - base) * height))
    ax.tick_params(labelsize=7)
    data = [np.asarray(d, dtype=float) for d in plot.data]
    series = list(plot.series)
    scales = dict(plot.scales or {})
    other: dict[str, Axes] = {}
    lines: dict[int, tuple[Axes, np.ndarray]] = {}
    x = data[0]
    for i, (y, s) in enumerate(zip(data[1:], series[1:], strict=False), start=1):
        scale = s.get("scale", "y")
        if scale != "y" and scale not in other:
            other[scale] = ax.twinx()
        target = ax if scale == "y" else other[scale]
        lines[i] = (target, y)
        width_px = s.get("width", 1.0)
        stroke = colour(s.get("stroke"), "#444444")
        points = s.get("points") or {}
        if width_px:
            dash = s.get("dash")
            target.plot(x, y, color=stroke, lw=float(width_px),
                        ls=(0, tuple(dash)) if dash else "-", label=s.get("label"))
        if points.get("show"):
            target.scatter(x, y, s=float(points.get("size", 4)) ** 2 * 0.5,
                           color=colour(points.get("fill") or s.get("stroke")),
                           label=None if width_px else s.get("label"))
    for band in plot.bands or ():
        i, j = band["series"]
        if i in lines and j in lines:
            target, yi = lines[i]
            target.fill_between(x, yi, lines[j][1], color=colour(band.get("fill")), lw=0)
    targets: list[tuple[str, Axes | None]] = [("x", None), ("y", ax), *other.items()]
    for name, on in targets:
        sc = scales.get(name) or {}
        rng = sc.get("range")
        if sc.get("auto") is False and isinstance(rng, list | tuple) and len(rng) == 2:
            if name == "x":
                ax.set_xlim(*rng)
            elif on is not None:
                on.set_ylim(*rng)
    for a in plot.axes or ():
        label = _text(a.get("label", ""))
        scale = a.get("scale")
        if scale is None and a is plot.axes[0]:
            ax.set_xlabel(label, fontsize=8)
        elif scale in other:
            other[scale].set_ylabel(label, fontsize=8)
            other[scale].tick_params(labelsize=7)
        elif label:
            ax.set_ylabel(label, fontsize=8)
    if keyed:
        handles, names = [], []
        for a in (ax, *other.values()):
            h, n = a.get_legend_handles_labels()
            handles += h
            names += n
        fig.legend(handles, names, fontsize=6, loc="lower center", ncol=4, frameon=False,
                   bbox_to_anchor=(left + width / 2, bottom), bbox_transform=fig.transFigure)
    fig.text(left + width / 2, bottom + height * 0.99, _fit(_text(plot.title), TITLE_CHARS),
             ha="center", va="top", fontsize=9)


# --- the composed picture ---------------------------------------------------------------------


def compose_png(scene: np.ndarray | None, plots: Sequence[Any], header: str = "") -> bytes:
    """One PNG: ``header`` (a line of text), the scene picture (H×W×3 or ×4 uint8) at the
    full width, and under it ``plots`` (viser plotly or uPlot handles) in rows of
    :data:`COLUMNS`."""
    buf = io.BytesIO()
    compose_figure(scene, plots, header).savefig(buf, format="png", dpi=DPI, facecolor="white")
    return buf.getvalue()


def compose_figure(scene: np.ndarray | None, plots: Sequence[Any], header: str = ""
                   ) -> Figure:
    """The matplotlib figure :func:`compose_png` saves."""
    from viser import GuiPlotlyHandle

    cols = COLUMNS
    rows = -(-len(plots) // cols)
    scene = None if scene is None else trim_sky(scene)
    width_in = CELL_IN[0] * cols
    scene_in = 0.0 if scene is None else width_in * scene.shape[0] / scene.shape[1]
    head_in = 0.45 if header else 0.1
    height_in = head_in + scene_in + rows * CELL_IN[1] + 0.1
    fig = Figure(figsize=(width_in, height_in), dpi=DPI, facecolor="white")
    if header:
        fig.text(0.01, 1 - 0.1 / height_in, _text(header), va="top", fontsize=9, family="monospace")
    if scene is not None:
        ax = fig.add_axes((0.0, 1 - (head_in + scene_in) / height_in, 1.0, scene_in / height_in))
        ax.imshow(scene)
        ax.set_axis_off()
    for n, plot in enumerate(plots):
        r, c = divmod(n, cols)
        rect = (c / cols, 1 - (head_in + scene_in + (r + 1) * CELL_IN[1]) / height_in,
                1 / cols, CELL_IN[1] / height_in)
        if isinstance(plot, GuiPlotlyHandle):
            draw_plotly(fig, rect, plot.figure)
        else:
            draw_uplot(fig, rect, plot)
    return fig


__all__ = ["COLUMNS", "colour", "compose_figure", "compose_png", "draw_plotly", "draw_uplot",
           "trim_sky"]
