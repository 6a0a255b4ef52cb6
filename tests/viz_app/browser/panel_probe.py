"""What a person sees of each plot in the page: text cut by the plot's box, a hover legend of
"--" values, a plot without a key; and where the tabs and the first plot sit in the window.

uPlot draws its texts on a canvas: ``plot_probe.INIT_JS`` (installed before the page loads)
records each ``fillText`` with its font size and baseline, so a tick label cut at the canvas'
top is found too. plotly draws SVG: its title, tick and legend texts are compared with the
plot's box.
"""

from __future__ import annotations

from typing import Any

from tests.viz_app.browser.plot_probe import INIT_JS

__all__ = ["INIT_JS", "plots", "tabs_top"]

PLOTS_JS = """() => {
 const out = [];
 const shown = e => { const r = e.getBoundingClientRect(); return r.width > 0 && r.height > 0; };
 for (const u of document.querySelectorAll('.uplot')) {
   if (!shown(u)) continue;
   const c = u.querySelector('canvas'), t = u.querySelector('.u-title'), probs = [];
   if (t && t.scrollWidth > t.clientWidth + 1) probs.push('title cut: ' + t.textContent);
   for (const x of (window.__uplotTexts.get(c) || [])) {
     if (x.rotated || !x.text.trim()) continue;
     const left = x.align === 'right' ? x.x - x.w : x.align === 'center' ? x.x - x.w / 2 : x.x;
     const top = x.base === 'middle' ? x.y - x.h / 2
       : (x.base === 'top' || x.base === 'hanging') ? x.y : x.y - x.h;
     if (left < -0.5 || left + x.w > c.width + 0.5) probs.push('cut at the side: ' + x.text);
     if (top < -0.5 || top + x.h > c.height + 0.5) probs.push('cut at the top: ' + x.text);
   }
   const leg = u.querySelector('.u-legend');
   const keyed = !!(leg && shown(leg));
   if (!keyed) probs.push('no legend');
   else if (leg.textContent.includes('--')) probs.push('hover legend of --');
   out.push({kind: 'uplot', title: t ? t.textContent : '', top: u.getBoundingClientRect().top,
             probs});
 }
 for (const p of document.querySelectorAll('.js-plotly-plot')) {
   if (!shown(p)) continue;
   const box = p.getBoundingClientRect(), probs = [];
   p.querySelectorAll('.gtitle, .xtick text, .ytick text, .g-xtitle text, .g-ytitle text, '
                      + '.legendtext, .cbtitle text').forEach(e => {
     const r = e.getBoundingClientRect();
     if (r.width > 0 && (r.left < box.left - 1 || r.right > box.right + 1
                         || r.top < box.top - 1 || r.bottom > box.bottom + 1))
       probs.push('outside the plot: ' + e.textContent.slice(0, 40)); });
   const keyed = p.querySelectorAll('.legend .traces').length > 0 || !!p.querySelector('.colorbar')
     || !!p.querySelector('.barlayer .trace');
   if (!keyed) probs.push('no legend, colour bar or bars');
   const t = p.querySelector('.gtitle');
   out.push({kind: 'plotly', title: t ? t.textContent : '', top: box.top, probs});
 }
 return out;
}"""

TABS_TOP_JS = """() => { const t = [...document.querySelectorAll('[role=tab]')]
  .find(e => e.textContent.trim() === 'Wind' && e.getBoundingClientRect().height > 0);
  return t ? t.getBoundingClientRect().top : null; }"""


def plots(page: Any) -> list[dict[str, Any]]:
    """Every plot shown now: its kind, title, top (px in the window) and problems."""
    return list(page.evaluate(PLOTS_JS))


def tabs_top(page: Any) -> float | None:
    return page.evaluate(TABS_TOP_JS)
