"""What uPlot drew in the page: every text it put on each plot's canvas (axis tick labels,
axis titles), read by wrapping the 2-D canvas's ``fillText`` before the page loads.

uPlot draws its axes on the canvas, not in the DOM, so a wrong x range (ticks up to
80,000,000 on a plot of 58 minutes) or a label cut by the axis' width is only visible there.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

# Each uPlot canvas keeps the texts of its last full redraw (a clearRect of the whole canvas
# starts a new one), with their font size (px) and baseline.
INIT_JS = """(() => {
  const P = CanvasRenderingContext2D.prototype;
  const fill = P.fillText, clear = P.clearRect;
  const texts = new WeakMap();
  window.__uplotTexts = texts;
  P.clearRect = function (x, y, w, h) {
    if (this.canvas && x <= 0 && y <= 0 && w >= this.canvas.width - 1) texts.set(this.canvas, []);
    return clear.apply(this, arguments);
  };
  P.fillText = function (text, x, y) {
    const c = this.canvas;
    if (c && c.closest && c.closest('.uplot')) {
      const m = this.getTransform();
      const list = texts.get(c) || []; texts.set(c, list);
      const px = parseFloat((this.font.match(/([\\d.]+)px/) || [0, 10])[1]);
      list.push({text: String(text), x: m.a * x + m.c * y + m.e, y: m.b * x + m.d * y + m.f,
                 w: this.measureText(String(text)).width, h: px, align: this.textAlign,
                 base: this.textBaseline, rotated: m.b !== 0 || m.c !== 0});
    }
    return fill.apply(this, arguments);
  };
})();"""

READ_JS = """() => [...document.querySelectorAll('.uplot')].map(u => {
  const c = u.querySelector('canvas');
  const title = u.querySelector('.u-title');
  return {title: title ? title.textContent : '', width: c ? c.width : 0,
          height: c ? c.height : 0, texts: c ? (window.__uplotTexts.get(c) || []) : []};
})"""

_NUMBER = re.compile(r"^[−-]?[\d,]*\.?\d+$")


def number(text: str) -> float | None:
    t = text.replace("−", "-").replace(",", "")
    return float(t) if _NUMBER.match(text.replace("−", "-")) else None


@dataclass
class PlotTexts:
    title: str
    width: float
    height: float
    texts: list[dict[str, Any]]

    def x_ticks(self) -> list[float]:
        """Values of the x axis' tick labels (centred, unrotated, in the lower part)."""
        return [v for t in self.texts
                if t["align"] == "center" and not t["rotated"] and t["y"] > 0.6 * self.height
                and (v := number(t["text"])) is not None]

    def clipped(self) -> list[str]:
        """Tick labels that stick out of the canvas on the left or right."""
        out = []
        for t in self.texts:
            if t["rotated"]:
                continue
            left = {"right": t["x"] - t["w"], "center": t["x"] - t["w"] / 2}.get(t["align"],
                                                                              t["x"])
            if left < -0.5 or left + t["w"] > self.width + 0.5:
                out.append(t["text"])
        return out


def uplot_texts(page: Any) -> list[PlotTexts]:
    return [PlotTexts(**p) for p in page.evaluate(READ_JS)]
