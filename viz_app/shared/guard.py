"""The one way settings travel between a tab's GUI handles and the app: the tab's guard.

Each tab's typed handles live beside the tab (``tabs/*/controls.py``); this module is what they
share.

Settings flow one way. A user's change of a handle runs its callback, which reads *all* of the
tab's handles into a new frozen settings object (``dataclasses.replace`` of the current one; a
value outside a widget's range or choices raises ValueError, since a browser can send anything)
and hands it to the tab's owner, which reruns once when it differs from what it has.

A value typed into a box outside the control's range never reaches a callback: the server
refuses it before viser stores it (``viz_app/server/typed_values.py``) and tells the tab through
:meth:`Guard.refuse`, the refusal the callbacks use for a value the settings refuse, with the one
wording of :func:`outside`.

The program writes handles only inside :meth:`Guard.writing`. viser runs ``on_update``
callbacks synchronously when Python assigns ``handle.value``; under the guard those callbacks
return at once, so a Reset that writes six handles applies the defaults once, not six times.
"""

from __future__ import annotations

import logging
import threading
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Protocol, TypeVar

log = logging.getLogger("viz_app")

S = TypeVar("S")


class SettingsControls(Protocol[S]):
    """A tab's typed handles (``tabs/*/controls.py``): read into settings, and put back."""

    def read(self, current: S) -> S: ...

    def show(self, s: S) -> None: ...


class Refused(ValueError):
    """A value the controls refused (out of range, not an option); the tab is told, with the
    range, and the server logs one line, no traceback."""


class Guard:
    """The tab's lock, its "the program is writing handles" flag, and every callback's wrapper.

    viser runs callbacks on a thread pool: each runs under ``lock`` (an RLock: the callbacks that
    an assignment runs synchronously, in the same thread, enter it again and find ``writing``).
    An error in a callback is shown to the tab, never raised into viser's pool.
    """

    def __init__(self, notify: Callable[[str, str], None]) -> None:
        self.lock = threading.RLock()
        self._notify = notify
        self._depth = 0

    def notify(self, title: str, body: str) -> None:
        """A notice in the tab (from any thread)."""
        self._notify(title, body)

    def refuse(self, text: str) -> None:
        """A value the tab does not take (out of range, not an option), the user's, not a
        fault: one line in the log, no traceback, and ``text`` in the tab's notice."""
        log.info("refused: %s", text)
        self._notify("Not applied", text)

    @contextmanager
    def writing(self) -> Iterator[None]:
        """Handles written in this block do not run their callbacks' actions."""
        with self.lock:
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1

    def read_or_revert(self, controls: SettingsControls[S], current: S, what: str) -> S:
        """``controls.read(current)``: new settings from the handles; a refused value puts
        ``current`` back in the handles and raises :class:`Refused` naming ``what``."""
        try:
            return controls.read(current)
        except ValueError as exc:
            with self.writing():
                controls.show(current)
            raise Refused(f"{what}: {exc}") from None

    def callback(self, action: Callable[[], None], *, locked: bool = True
                 ) -> Callable[[Any], None]:
        """A viser callback running ``action`` once per user action (``locked``: under the lock;
        False for an action that waits on the browser and must not block the tab meanwhile)."""

        def run(_event: Any) -> None:
            try:
                if not locked:
                    action()
                    return
                with self.lock:
                    if self._depth:
                        return  # the program's own write, not the user's
                    action()
            except Refused as exc:  # a value out of its range: the user's, not a fault
                self.refuse(str(exc))
            except Exception as exc:
                log.warning("callback failed: %s\n%s", exc, traceback.format_exc())
                self._notify("Not applied", str(exc))

        return run


def check_range(name: str, handle: Any) -> float:
    """The handle's value when inside the widget's range, ValueError otherwise. The settings
    object it goes into checks it against the core's limits (``core.limits``, the table the
    command line checks with too)."""
    v = float(handle.value)
    if not handle.min <= v <= handle.max:  # also refuses NaN
        raise ValueError(outside(name, handle.value, handle.min, handle.max))
    return v


def outside(name: str, value: object, lo: object, hi: object) -> str:
    """The one wording of a value outside a control's range (``None``: no bound that side):
    "R_alt = 100.0 is outside 0.25..25.0"."""
    if lo is None:
        return f"{name} = {value} is over its maximum {hi}"
    if hi is None:
        return f"{name} = {value} is under its minimum {lo}"
    return f"{name} = {value} is outside {lo}..{hi}"


def check_choice(name: str, handle: Any) -> str:
    v = str(handle.value)
    if v not in handle.options:
        raise ValueError(f"{name} = {handle.value!r} is not one of {', '.join(handle.options)}")
    return v
