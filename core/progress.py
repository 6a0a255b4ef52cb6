"""A terminal progress bar that appears only when the work takes longer than a second."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """``bar.update(done)`` as work proceeds, ``bar.close()`` at the end. Writes to stderr."""

    def __init__(self, total: int, label: str, *, delay_s: float = 1.0,
                 stream: TextIO | None = None) -> None:
        self.total, self.label, self.delay_s = max(int(total), 1), label, delay_s
        self.stream = stream if stream is not None else sys.stderr
        self.start = time.perf_counter()
        self.shown = False
        self._last = 0.0
        # On a terminal the bar redraws in place; into a file or pipe only the last line goes.
        self.live = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, done: int, total: int | None = None) -> None:
        """As a ``progress(done, total)`` callback; closes the bar when done reaches total."""
        if total is not None:
            self.total = max(int(total), 1)
        self.update(done)
        if done >= self.total:
            self.close()

    def update(self, done: int) -> None:
        now = time.perf_counter()
        if now - self.start < self.delay_s or now - self._last < 0.1:
            return
        self._last, self.shown = now, True
        if not self.live:
            return
        frac = min(max(done / self.total, 0.0), 1.0)
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        self.stream.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}% {now - self.start:5.1f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.shown:
            self.shown = False
            done = f"\r{self.label} [{'#' * 30}] 100.0%"
            prefix = done if self.live else f"{self.label}: done in"
            self.stream.write(f"{prefix} {time.perf_counter() - self.start:5.1f} s\n")
            self.stream.flush()
