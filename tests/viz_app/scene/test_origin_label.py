"""The scene's centre is called an airport only where openap's airport table has one."""

from __future__ import annotations

import pytest

from core import load_flight
from tests.conftest import SAMPLES
from viz_app.scene.terminal import origin_label


@pytest.mark.parametrize(("name", "label"), [
    ("sample.csv", "airport EHAM (file origin 52.317, 4.826)"),
    ("climb_AFR34ZG_LFPG.csv", "airport LFPG (file origin"),
    ("climb_qar_a320.csv", "file origin 48.007, 2.000: no airport within 5 NM"),
])
def test_the_origin_is_named_for_what_is_there(name: str, label: str) -> None:
    assert origin_label(*load_flight(SAMPLES / name).origin).startswith(label)
