"""The choices in Chromium: a binary upload is refused with the core's one-line error and the
tab stays on its file; the "Flight file" dropdown switches the tab to another bundled file
(the scene, the status and the plots are the new file's), the Mass tab of a file without a
type waits with the reason until a type is picked in "Aircraft type", and a click on an
aircraft in the 3-D scene makes it the mass target. Screenshots go where VIZ_APP_CHOICES_SHOT
says (a folder), else to a temporary folder."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SAMPLES
from tests.viz_app.browser.chromium import (
    CANVAS_COLOURS_JS,
    PAGE_TIMEOUT_MS,
    chromium_page,
    wait_until,
)
from tests.viz_app.conftest import args_for
from viz_app.scene.geometry import to_scene
from viz_app.server.serve import App, build_app

pytestmark = pytest.mark.browser
SHOT_ENV = "VIZ_APP_CHOICES_SHOT"
CLIMB = "climb_BAW3AK_LFBO.csv"

# a coarse fingerprint of the 3-D canvas: every 97th pixel's colour
CANVAS_SAMPLE_JS = """() => {
  const cs = [...document.querySelectorAll('canvas')];
  const c = cs.reduce((a, b) => (a.width * a.height >= b.width * b.height ? a : b));
  const o = document.createElement('canvas'); o.width = c.width; o.height = c.height;
  const g = o.getContext('2d'); g.clearRect(0, 0, o.width, o.height); g.drawImage(c, 0, 0);
  const d = g.getImageData(0, 0, o.width, o.height).data; const out = [];
  for (let i = 0; i < d.length; i += 4 * 97) out.push((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
  return out;
}"""
CANVAS_BOX_JS = """() => {
  const cs = [...document.querySelectorAll('canvas')];
  const c = cs.reduce((a, b) => (a.width * a.height >= b.width * b.height ? a : b));
  const r = c.getBoundingClientRect(); return [r.left, r.top, r.width, r.height];
}"""


def _session(app: App, cid: int):
    return app.sessions.get(cid)


def _screen_xy(cam, box: list[float], p: np.ndarray) -> tuple[float, float] | None:
    """Page pixel of scene point ``p`` seen by a viser camera (OpenCV frame: +z forward,
    +y down; ``fov`` vertical)."""
    w, x, y, z = cam.wxyz
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    pc = R.T @ (np.asarray(p, float) - np.asarray(cam.position, float))
    if pc[2] <= 0:
        return None
    left, top, width, height = box
    f = 0.5 * height / np.tan(0.5 * cam.fov)
    u, v = width / 2 + f * pc[0] / pc[2], height / 2 + f * pc[1] / pc[2]
    if not (5 < u < width - 5 and 5 < v < height - 5):
        return None
    return left + u, top + v


def test_switch_file_type_and_click_in_chromium(browser_ok: None, tmp_path: Path) -> None:
    shots = Path(os.environ.get(SHOT_ENV) or tmp_path)
    shots.mkdir(parents=True, exist_ok=True)
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        with chromium_page(f"http://127.0.0.1:{app.port}", width=1366, height=768) as page:
            wait_until(lambda: app.sessions)
            (cid,) = app.sessions
            first = app.sessions[cid]
            wait_until(lambda: page.evaluate(CANVAS_COLOURS_JS) > 20)
            plot = page.locator(".js-plotly-plot").first  # the wind profile
            wait_until(lambda: "profile at" in plot.inner_html())
            time.sleep(1.0)
            before = np.array(page.evaluate(CANVAS_SAMPLE_JS))
            page.screenshot(path=str(shots / "choices-before.png"))

            # a hostile upload (binary, a path for a name): the one-line error, the tab stays
            bad = tmp_path / "evil.csv"
            bad.write_bytes(bytes(range(256)) * 64)
            page.get_by_text("Flight: sample.csv", exact=True).click()  # closed at first
            with page.expect_file_chooser() as chooser:
                page.get_by_role("button", name="Upload a flight file", exact=True).click()
            chooser.value.set_files(str(bad))
            page.get_by_text("Upload refused", exact=True).first.wait_for()
            page.get_by_text("evil.csv: ", exact=False).first.wait_for()
            assert app.sessions[cid] is first and first.app.flight.path.name == "sample.csv"
            page.screenshot(path=str(shots / "choices-upload-refused.png"))
            time.sleep(0.2)

            # the Flight file dropdown → the tab is rebuilt on the climb
            page.get_by_role("combobox", name="Flight file", exact=True).click()
            page.get_by_role("option", name=CLIMB, exact=True).click()
            wait_until(lambda: (s := _session(app, cid)) is not None and s is not first
                       and s.app.flight.path.name == CLIMB, timeout=PAGE_TIMEOUT_MS / 1000)
            s = app.sessions[cid]
            page.get_by_text(f"Flight: {CLIMB}", exact=True).click()  # the rebuilt tab's folder
            page.get_by_text(f"{len(s.app.flight.aircraft)} aircraft over "
                             f"{s.app.duration_s / 60:.0f} min").first.wait_for()
            # the profile plot of the new file (a new plot element, with its own bins)
            wait_until(lambda: "profile at" in page.locator(".js-plotly-plot").first.inner_html())
            # the clock shows the climb's date, not the sample's
            page.get_by_text(" aircraft in the air").first.wait_for()
            time.sleep(2.0)  # the software renderer draws the new scene
            after = np.array(page.evaluate(CANVAS_SAMPLE_JS))
            changed = float(np.mean(before != after)) if len(before) == len(after) else 1.0
            assert changed > 0.01, f"the 3-D scene did not change ({changed:.3%} of pixels)"
            assert page.evaluate(CANVAS_COLOURS_JS) > 20
            page.screenshot(path=str(shots / "choices-after-switch.png"))

            # the climb has no typecode: the Mass tab waits with the reason, then runs
            page.get_by_role("tab", name="Mass", exact=True).click()
            page.get_by_text("pick it under").first.wait_for()
            assert s.mass.controls.noise.disabled
            page.screenshot(path=str(shots / "choices-mass-waits.png"))
            page.get_by_role("combobox", name="Aircraft type", exact=True).click()
            page.get_by_role("option", name="A320", exact=True).click()
            wait_until(lambda: s.mass.runner.aircraft == "A320")
            wait_until(lambda: len(s.mass.runner.snapshots) > 5, timeout=PAGE_TIMEOUT_MS / 1000)
            assert not s.mass.controls.noise.disabled
            page.get_by_text("(A320)", exact=False).first.wait_for()
            time.sleep(1.5)
            page.screenshot(path=str(shots / "choices-mass-runs.png"))

            # back to the sample (bundled, shared) and click a non-target aircraft in the scene
            page.get_by_role("combobox", name="Flight file", exact=True).click()
            page.get_by_role("option", name="sample.csv", exact=True).click()
            wait_until(lambda: (t := _session(app, cid)) is not None and t is not s
                       and t.app.flight.path.name == "sample.csv",
                       timeout=PAGE_TIMEOUT_MS / 1000)
            t = app.sessions[cid]
            assert t.app is first.app  # the library kept it: not read again
            time.sleep(2.0)
            box = page.evaluate(CANVAS_BOX_JS)
            now = t.app.traffic.at(t.now)
            pos = to_scene(now.east_m, now.north_m, now.alt_ft)
            cam = t.client.camera
            xy = {i: p for i in range(len(pos)) if (p := _screen_xy(cam, box, pos[i])) is not None}
            # an aircraft alone on the screen (no other within 40 px), the nearest to the camera
            alone = [i for i in xy if now.icao24[i] != t.mass.runner.target and all(
                np.hypot(xy[i][0] - xy[j][0], xy[i][1] - xy[j][1]) > 40 for j in xy if j != i)]
            assert alone, "no aircraft other than the target alone in view"
            k = min(alone, key=lambda i: np.linalg.norm(pos[i] - np.asarray(cam.position)))
            icao = str(now.icao24[k])
            gen = t.mass.runner.generation
            # the mesh is a few pixels wide: click at its centre, then a few pixels around it
            for dx, dy in ((0, 0), (3, 0), (-3, 0), (0, 3), (0, -3), (6, 0), (-6, 0)):
                page.mouse.click(xy[k][0] + dx, xy[k][1] + dy)
                try:
                    wait_until(lambda: t.mass.runner.target == icao, timeout=8)
                    break
                except AssertionError:
                    continue
            assert t.mass.runner.target == icao, f"no click hit {icao}"
            assert t.mass.runner.generation > gen
            assert t.mass.choice.read()[0] == icao
            def label() -> str:
                h = t.client.scene.get_handle_by_name("/tracks/target/label")
                return h.text if h is not None else ""

            wait_until(lambda: icao in label(), timeout=60)  # the highlight follows
            page.get_by_role("tab", name="Mass", exact=True).click()
            time.sleep(1.5)
            page.screenshot(path=str(shots / "choices-clicked-target.png"))
    finally:
        app.stop()
