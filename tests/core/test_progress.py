"""The progress bar: silent for short work, a bar on a terminal, one line into a file."""

from __future__ import annotations

import io

from core.progress import ProgressBar


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_when_quick():
    out = io.StringIO()
    bar = ProgressBar(10, "work", delay_s=60.0, stream=out)
    for i in range(11):
        bar(i, 10)
    assert out.getvalue() == ""


def test_bar_on_terminal_and_one_line_in_a_file():
    tty, plain = _Tty(), io.StringIO()
    for stream in (tty, plain):
        bar = ProgressBar(4, "work", delay_s=0.0, stream=stream)
        bar._last = -1.0  # no throttling in the test
        bar(2, 4)
        bar._last = -1.0
        bar(4, 4)
    assert "\rwork [" in tty.getvalue() and "100.0%" in tty.getvalue()
    assert plain.getvalue().startswith("work: done in") and plain.getvalue().count("\n") == 1
