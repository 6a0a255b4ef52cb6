"""Fixtures and helpers shared by the app's tests: a real viser server, the app on a file
(``args_for``), fake browser tabs on it (``connect``, ``tab``) and waiting for what they do."""

from __future__ import annotations

import argparse
import io
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from core.flight import load_flight
from core.mass.filter import FilterParams, run_mass_filter
from core.mass.noise import NOISE_MODELS
from core.mass.performance import performance
from core.mass.segment import climb_segment
from core.mass.simulate import simulate_climb
from core.mass.window import SegmentWindow
from core.wind.estimate import estimate_wind
from tests.conftest import SCHIPHOL
from tests.viz_app.fake_client import FakeClient
from tests.viz_app.ports import free_port
from viz_app.server.serve import App, build_app
from viz_app.session.session import Session
from viz_app.shared.plot_image import CELL_IN, COLUMNS, DPI


@pytest.fixture(scope="module")
def server() -> Iterator[object]:
    """A real viser server on a free loopback port, for panels that set plot data."""
    import viser

    srv = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield srv
    srv.stop()


def args_for(path: Path, **kw: object) -> argparse.Namespace:
    """The server's arguments for ``path``; 10,000 particles unless given (a tab's default is
    100,000: tests/viz_app/tabs/mass/test_tab_default.py), so that the suite's many runs stay
    quick."""
    base = dict(flight=path, host="127.0.0.1", port=free_port(), aircraft=None, target=None,
                own=None, ground=None, particles=10_000)
    base.update(kw)
    return argparse.Namespace(**base)


def wait_for(pred, timeout: float = 20.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return
        time.sleep(0.02)
    raise AssertionError("condition not met in time")


def connect(app: App, client: Callable[[int], FakeClient] = FakeClient
            ) -> tuple[FakeClient, Session]:
    """A fake tab (``client``: FakeClient or a subclass) on ``app``, and its session."""
    before = set(app.sessions)
    c = client(app.port)
    wait_for(lambda: set(app.sessions) - before)
    (cid,) = set(app.sessions) - before
    return c, app.sessions[cid]


@contextmanager
def tab(app: App) -> Iterator[Session]:
    """A browser tab on ``app`` for the duration of the block: its session."""
    c, s = connect(app)
    try:
        yield s
    finally:
        c.close()


@pytest.fixture(scope="module")
def schiphol_app() -> Iterator[App]:
    # the target is given, so the app does not search the hour for a climb (2 s)
    app = build_app(args_for(SCHIPHOL, target="4851b3"))
    yield app
    app.stop()


@pytest.fixture(scope="module")
def climb_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from core.mass.simulate import simulate_climb

    df = simulate_climb("A320", 65000.0, 0.96, noise="n2", seed=3, duration_s=60,
                        wind=(5.0, -3.0))
    path = tmp_path_factory.mktemp("sim") / "climb.csv"
    df.to_csv(path, index=False)
    return path


def profile_tips(session: Session) -> np.ndarray:
    h = session.client.scene.get_handle_by_name("/wind/profile")
    assert h is not None
    pts = np.asarray(h.points)
    return pts[:, 1, :2] - pts[:, 0, :2]


def click(button: object) -> None:
    """Press a viser button as the browser would: its callbacks run synchronously."""
    button.value = True  # type: ignore[attr-defined]


def done(s: Session) -> bool:
    r = s.mass.runner
    return r.done and not r.running and s.mass.controls.progress.value == 100.0


def screenshot_cells(png: bytes, n_plots: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """A screenshot PNG split into the scene above and one image per plot cell below."""
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    cell_h, cell_w = int(CELL_IN[1] * DPI), int(CELL_IN[0] * DPI)
    rows = -(-n_plots // COLUMNS)
    top = img.shape[0] - rows * cell_h - int(0.1 * DPI)
    cells = [img[top + r * cell_h: top + (r + 1) * cell_h, c * cell_w:(c + 1) * cell_w]
             for r, c in (divmod(i, COLUMNS) for i in range(n_plots))]
    return img[:top], cells


FIRST_50S = SegmentWindow(0, 50, relative=True)  # the first 50 s of the climb


@pytest.fixture(scope="module")
def schiphol_wind(schiphol_flight):
    return estimate_wind(schiphol_flight)


@pytest.fixture(scope="module")
def climb(tmp_path_factory: pytest.TempPathFactory):
    """A simulated B737 climb with n3 noise, NACp/NACv columns removed."""
    path = Path(tmp_path_factory.mktemp("climb")) / "climb.csv"
    frame = simulate_climb("B737", 58_000.0, 0.95, noise="n3", seed=4, duration_s=50)
    frame.drop(columns=["nacp", "nacv"]).to_csv(path, index=False)
    return load_flight(path)


@pytest.fixture(scope="module")
def snapshots(climb):
    seg = climb_segment(climb, "5ab737", segment=FIRST_50S)
    params = FilterParams(perf=performance("B737"), noise=NOISE_MODELS["n3"], particles=1500,
                          display_max=500)
    return list(run_mass_filter(seg.observations, params, seed=2))


def join(app: App, *clients: tuple[str, str | None]) -> list[Session]:
    """Sessions of clients opening (path, cookie), connected all at once, in their order."""
    before = set(app.sessions)
    out = [FakeClient(app.port, p, c) for p, c in clients]
    wait_for(lambda: len(set(app.sessions) - before) == len(out), timeout=120)
    new = sorted(set(app.sessions) - before)
    app.test_clients = getattr(app, "test_clients", []) + out  # type: ignore[attr-defined]
    return [app.sessions[c] for c in new]
