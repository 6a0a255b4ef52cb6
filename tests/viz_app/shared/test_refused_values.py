"""A value typed out of its range is refused with the range in the tab's notice, and the
server's log holds one line for it, not a traceback."""

from __future__ import annotations

import logging

import pytest

from tests.conftest import SAMPLES
from tests.viz_app.conftest import args_for, tab
from viz_app.server.serve import build_app


def test_an_out_of_range_box_is_refused_in_one_line(caplog: pytest.LogCaptureFixture,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    app = build_app(args_for(SAMPLES / "sample.csv", particles=1000))
    try:
        with tab(app) as s:
            notices: list[tuple[str, str]] = []
            monkeypatch.setattr(s.guard, "_notify", lambda title, body:
                                notices.append((title, body)))
            before = s.wind.settings.r_alt
            with caplog.at_level(logging.DEBUG, logger="viz_app"):
                s.wind.controls.r_alt.value = 1e5  # typed into R_alt's box
            assert s.wind.settings.r_alt == before == s.wind.controls.r_alt.value
            assert notices and notices[-1][0] == "Not applied"
            assert "R_alt = 100000.0 is outside" in notices[-1][1] and "10000.0" in notices[-1][1]
            text = caplog.text
            assert "refused: wind settings: R_alt = 100000.0 is outside" in text
            assert "Traceback" not in text and "callback failed" not in text
    finally:
        app.stop()
