"""The Export tab of a live tab: the files record the settings shown in the tab, are named by
flight, time and settings, the picture holds the plots, the recording spans what was asked.

The tab's client is replaced by a stub that keeps the downloads and answers the screenshot
with a known picture (a headless test has no browser to render the canvas).
"""

from __future__ import annotations

import io
import json
import re
from collections.abc import Iterator
from typing import Any

import msgspec
import numpy as np
import pandas as pd
import pytest
import zstandard

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, screenshot_cells, tab, wait_for
from viz_app.scene.geometry import to_scene
from viz_app.server.serve import App, build_app
from viz_app.shared.playback import FPS
from viz_app.shared.plot_image import CELL_IN, COLUMNS, DPI
from viz_app.tabs.export.formats import estimates_csv
from viz_app.tabs.export.recording import MAX_FRAMES

SAFE = re.compile(r"^[A-Za-z0-9._-]+$")
SCENE_RGB = (255, 0, 255)  # the stub's "rendered canvas"


class StubClient:
    """What ExportTab uses of a viser ClientHandle: downloads kept, a magenta render."""

    def __init__(self, client_id: int) -> None:
        self.client_id = client_id
        self.files: dict[str, bytes] = {}

    def send_file_download(self, name: str, data: bytes, **_: Any) -> None:
        self.files[name] = data

    def get_render(self, height: int, width: int, **_: Any) -> np.ndarray:
        return np.broadcast_to(np.array(SCENE_RGB, np.uint8), (height, width, 3)).copy()


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    a = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    yield a
    a.stop()


def _stub(s: Any) -> StubClient:
    stub = StubClient(s.client.client_id)
    s.exports.client = stub
    return stub


def _click(button: Any) -> None:
    button.value = True  # runs its callbacks, as a browser click


def test_json_and_csv_record_the_settings_in_the_tab(app: App) -> None:
    with tab(app) as s:
        stub = _stub(s)
        w, m = s.wind.controls, s.mass.controls
        w.alpha.value, w.q.value, w.r_alt.value = 2.5, 0.02, 16.0
        w.bin_ft.value = "1000"
        m.noise.value, m.kernel.value, m.seed.value = "n2", "paper", 7
        m.particles.value = "10000"
        s.playback.controls.time_slider.value = 1234
        _click(s.exports.controls.json)
        _click(s.exports.controls.csv)
        name_j, name_c = s.exports.last["json"], s.exports.last["csv"]
        out = json.loads(stub.files[name_j])["settings"]
        # the values in the tab's controls, and the ones set above
        assert out["wind"]["alpha"] == pytest.approx(float(w.alpha.value)) == 2.5
        assert out["wind"]["q"] == pytest.approx(float(w.q.value)) == 0.02
        assert out["wind"]["r_alt"] == pytest.approx(float(w.r_alt.value)) == 16.0
        assert out["wind"]["bin_ft"] == float(w.bin_ft.value) == 1000.0
        assert (out["mass"]["noise_model"], out["mass"]["kernel"]) == ("n2", "paper")
        assert out["mass"]["seed"] == int(m.seed.value) == 7
        assert out["mass"]["particles"] == int(m.particles.value) == 10000
        assert out["flight"] == "sample.csv" and out["target"] == s.app.target
        assert out["time_s"] == pytest.approx(1234.0)
        assert out["time_utc"].startswith("20") and out["time_utc"].endswith("Z")
        # the CSV: the same settings above its header, then the estimates
        data = stub.files[name_c].decode()
        pre = dict(line[2:].split(": ", 1) for line in data.splitlines()
                   if line.startswith("# ") and ": " in line)
        assert float(pre["wind.alpha"]) == 2.5 and float(pre["wind.bin_ft"]) == 1000.0
        assert float(pre["wind.q"]) == 0.02 and float(pre["wind.r_alt"]) == 16.0
        assert pre["mass.noise_model"] == "n2" and pre["mass.kernel"] == "paper"
        assert int(pre["mass.seed"]) == 7 and int(pre["mass.particles"]) == 10000
        body = pd.read_csv(io.StringIO(data), comment="#")
        ref = pd.read_csv(io.BytesIO(estimates_csv(s.wind.estimate)))
        wind = body[body["section"] == "wind"].reset_index(drop=True)
        pd.testing.assert_frame_equal(wind, ref, check_dtype=False)
        assert wind["altitude_ft"].nunique() == 11  # the 1,000 ft bins
        # the names: flight, time and settings, safe characters only
        for name in (name_j, name_c):
            assert SAFE.match(name), name
            stem = name.rsplit(".", 1)[0]
            for part in ("sample", "a2.5", "q0.02", "r16", "b1000", "n2", "paper", "s7",
                         "N10000"):
                assert part in stem.split("_"), (part, name)
        clock = pd.Timestamp(s.now, unit="s").strftime("%Y%m%dT%H%M%SZ")
        assert clock in name_j
        # the notice is under the button, in the tab
        note = s.exports.notes["json"]
        assert note.visible and name_j in note.content


def test_screenshot_holds_the_scene_and_every_plot(app: App) -> None:
    with tab(app) as s:
        stub = _stub(s)
        wait_for(lambda: s.mass.runner.done, timeout=120)
        s.redraw()
        _click(s.exports.controls.screenshot)
        s.exports.waits.thread.join(60)
        name = s.exports.last["png"]
        assert SAFE.match(name) and name.endswith(".png") and "sample" in name
        png = stub.files[name]
        plots = s.plots()
        assert len(plots) == 7  # profile, √P, Fig. 12, cloud, m, η, ESS
        scene, cells = screenshot_cells(png, len(plots))
        assert scene.shape[1] == COLUMNS * CELL_IN[0] * DPI
        magenta = np.all(scene == SCENE_RGB, axis=-1).mean()
        assert magenta > 0.8  # the browser's picture fills the top, at its aspect
        for plot, cell in zip(plots, cells, strict=True):
            ink = np.any(cell < 235, axis=-1).mean()  # not white paper
            colours = len(np.unique(cell.reshape(-1, 3)[::7], axis=0))
            assert ink > 0.03 and colours > 15, (getattr(plot, "title", "plotly"), ink, colours)
            assert not np.all(cell == SCENE_RGB, axis=-1).any()  # below the scene
        # the estimate's line (#1f77b4) is in the profile's cell, the ESS line in its own
        for i in (0, 6):
            near = np.abs(cells[i].astype(int) - (31, 119, 180)).sum(axis=-1) < 30
            assert near.mean() > 0.002, i
        assert name in s.exports.notes["png"].content


def _viser_file(data: bytes) -> tuple[dict[str, Any], list[bytes]]:
    """A .viser file (viser 1.1): uint64 size, zstd of [uint64 n, msgpack(n), buffers
    aligned to 8 bytes]."""
    raw = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=1 << 31)
    n = int.from_bytes(raw[:8], "little")
    meta = msgspec.msgpack.decode(raw[8:8 + n])
    bufs, off = [], 8 + n
    for size in meta["binaryBufferLengths"]:
        off += (8 - off % 8) % 8
        bufs.append(raw[off:off + size])
        off += size
    return meta, bufs


def _positions(meta: dict[str, Any], bufs: list[bytes]) -> list[tuple[float, np.ndarray]]:
    """(time, aircraft positions) of every frame's aircraft meshes."""
    out = []
    for t, m in meta["messages"]:
        if m.get("type") == "BatchedMeshesMessage" and m.get("name") == "/aircraft":
            ref = m["props"]["batched_positions"]
            out.append((t, np.frombuffer(bufs[ref["__binary_index"]], ref["dtype"])))
    return out


def test_recording_of_the_whole_file_spans_it_at_the_tabs_camera(app: App) -> None:
    with tab(app) as s:
        stub = _stub(s)
        s.exports.span.value = "the whole file"
        _click(s.exports.controls.recording)
        assert s.exports.controls.recording.disabled  # one at a time, the tab goes on
        s.exports.recorder.join(300)
        name = s.exports.last["viser"]
        assert SAFE.match(name) and name.endswith("_whole.viser")
        meta, bufs = _viser_file(stub.files[name])
        a = s.app
        step = np.ceil(a.duration_s / (MAX_FRAMES - 1))
        frames = int(a.duration_s // step) + 1
        assert frames <= MAX_FRAMES
        assert meta["durationSeconds"] == pytest.approx(frames / FPS)
        pos = _positions(meta, bufs)
        # the first and last frames: the traffic at the file's first and last frame times
        for t, p in (pos[0], pos[-1]):
            now = a.traffic.at(a.t_start + round(t * FPS) * step)
            want = to_scene(now.east_m, now.north_m, now.alt_ft).astype(np.float32).ravel()
            np.testing.assert_allclose(p, want, rtol=1e-5, atol=1e-4)
        assert pos[-1][0] == pytest.approx((frames - 1) / FPS)
        assert a.t_start + (frames - 1) * step >= a.t_start + a.duration_s - step
        # it opens at the camera the tab's browser reported (the fake client's)
        cams = {m["type"]: m for _, m in meta["messages"] if "Camera" in m.get("type", "")}
        assert cams["SetCameraPositionMessage"]["position"] == [0.0, -30.0, 20.0]
        assert cams["SetCameraLookAtMessage"]["look_at"] == [0.0, 0.0, 0.0]
        assert not s.exports.controls.recording.disabled and not s.exports.progress.visible
        assert f"{frames} frames" in s.exports.notes["viser"].content
