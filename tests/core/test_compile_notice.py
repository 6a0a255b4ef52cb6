"""The watch on numba's compiles (``core.compile_notice``): it hears a compile, in any thread,
says so once, and hears neither a function already compiled nor anything after its block."""

from __future__ import annotations

import threading

import numba

from core import watching_compiles


def _fresh():
    """A function numba has not compiled yet (no disk cache: each call of this makes a new one)."""
    @numba.njit
    def plus_one(x):
        return x + 1
    return plus_one


def test_a_compile_is_heard_and_said_once() -> None:
    said: list[str] = []
    f, g = _fresh(), _fresh()
    with watching_compiles(lambda: said.append("compiling")) as watch:
        assert f(1) == 2 and watch.compiles == 1 and not watch.compiling
        assert f(2) == 3 and watch.compiles == 1  # compiled already: nothing new
        assert f(1.5) == 2.5 and watch.compiles == 2  # a new signature compiles again
        worker = threading.Thread(target=g, args=(1,))  # another thread's compile
        worker.start()
        worker.join()
        assert watch.compiles == 3
    assert said == ["compiling"]  # said at the first only
    assert watch.seconds > 0.0
    _fresh()(1)  # after the block: not heard
    assert watch.compiles == 3


def test_nothing_is_said_when_nothing_compiles() -> None:
    f = _fresh()
    f(1)
    said: list[str] = []
    with watching_compiles(lambda: said.append("compiling")) as watch:
        assert f(3) == 4
    assert watch.compiles == 0 and watch.seconds == 0.0 and said == []


def test_a_notice_that_fails_does_not_break_the_compile(caplog) -> None:
    """The notice runs inside numba's compile: what it raises is logged, the compile goes on."""
    def broken(*_: object) -> None:
        raise OSError("stderr is gone")

    f = _fresh()
    with watching_compiles(broken) as watch:
        watch.on_busy = broken
        assert f(4) == 5
    assert watch.compiles == 1 and "a compile notice failed" in caplog.text
