"""Waiting on one browser without holding viser's shared worker pool.

viser runs every tab's callbacks on one pool of 32 threads. A callback that waits for its
browser (the Screenshot button waits for the rendered picture) holds a worker until the answer
comes; a tab that never answers, clicked 32 times, stalled every other tab. A
:class:`ClientWaits` of a tab runs such a wait on a thread of its own, with a time limit, one
at a time: further clicks while one is pending are answered at once ("still waiting"), so a tab
can only slow itself.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

log = logging.getLogger("viz_app")
SCREENSHOT_TIMEOUT_S = 20.0  # a 1280×720 PNG takes well under a second in a live browser


class ClientWaits:
    """Runs one wait on a client at a time, off the shared pool."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._busy = threading.Lock()
        self.thread: threading.Thread | None = None

    @property
    def pending(self) -> bool:
        return self._busy.locked()

    def start(self, wait: Callable[[], None], on_error: Callable[[Exception], None]) -> bool:
        """Run ``wait`` in the background; False (and nothing run) while one is pending."""
        if not self._busy.acquire(blocking=False):
            return False

        def run() -> None:
            try:
                wait()
            except Exception as exc:
                log.info("%s: %s", self.name, exc)
                on_error(exc)
            finally:
                self._busy.release()

        self.thread = threading.Thread(target=run, daemon=True, name=self.name)
        self.thread.start()
        return True
