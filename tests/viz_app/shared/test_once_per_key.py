"""OncePerKey: one computation per key under concurrent asks; errors are not kept."""

from __future__ import annotations

import threading

import pytest

from tests.viz_app.shared.conftest import ask_at_once
from viz_app.shared.once_per_key import OncePerKey


class Store:
    """An owner of the kind the flight library and the run cache are: a dict under a lock."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.values: dict[str, object] = {}
        self.once: OncePerKey[object] = OncePerKey(self.lock)

    def get(self, key: str, compute) -> object:
        return self.once.get(key, lambda: self.values.get(key), compute,
                             lambda v: self.values.__setitem__(key, v))



def test_concurrent_asks_for_one_key_compute_once_and_share_the_value() -> None:
    store = Store()
    calls, out = ask_at_once(lambda compute: store.get("a", compute))
    assert calls == 1 and len(out) == 8 and len({id(o) for o in out}) == 1
    assert store.once.pending == 0


def test_a_slow_key_does_not_hold_up_another() -> None:
    store, gate = Store(), threading.Event()
    slow = threading.Thread(target=lambda: store.get("slow", lambda: (gate.wait(5), "s")[1]))
    slow.start()
    try:
        fast_done = threading.Event()
        threading.Thread(target=lambda: (store.get("fast", lambda: "f"), fast_done.set())).start()
        assert fast_done.wait(2), "a second key waited for the first key's computation"
        assert store.values["fast"] == "f" and "slow" not in store.values
    finally:
        gate.set()
        slow.join()
    assert store.values["slow"] == "s"


def test_an_error_is_raised_not_stored_and_the_next_ask_computes_again() -> None:
    store = Store()

    def fail() -> object:
        raise ValueError("bad file")

    for key in ("a", "b", "c"):
        with pytest.raises(ValueError, match="bad file"):
            store.get(key, fail)
    assert store.values == {} and store.once.pending == 0  # failed keys leave no lock behind
    assert store.get("a", lambda: 42) == 42 and store.get("a", lambda: 0) == 42
