"""A view of the app as a short URL query: time, tab, lesson, wind and mass settings.

A :class:`ViewState` holds what a deep link, a preset or the classroom's lead tab gives; a
field left None is not given (the tab keeps its own). :func:`encode` writes it as a query such
as ``t=1800&tab=learn&lesson=wind-s-and-k&alpha=3``; :func:`decode` reads one back, checking
each value's form only (a number is finite, a name is short and plain) and refusing an unknown
key: it returns what it could read and one message per value it refused. Whether a value fits
this file and these controls (a time within the file, a bin width the dropdown offers) is
decided where the state is applied, by the controls themselves
(:mod:`viz_app.server.view_apply`).

Names (tab, lesson stage) travel as slugs: lower case, words joined by ``-``
(``"wind: S and K"`` → ``wind-s-and-k``), matched against the labels the app shows.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any
from urllib.parse import parse_qsl, quote

MAX_QUERY = 2000  # characters of a link's query read at all
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9 _:.+×()-]{0,119}$")


def slug(label: str) -> str:
    """``"wind: S and K"`` → ``"wind-s-and-k"`` (how labels travel in links)."""
    return re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")


@dataclass(frozen=True)
class ViewState:
    """What a link sets (None: not given)."""

    file: str | None = None  # a name of the server's flight library (not an upload)
    time_s: int | None = None  # seconds since the file's first report
    playing: bool | None = None
    speed: str | None = None  # a playback speed label, e.g. "10×"
    tab: str | None = None  # slug of a tab label
    lesson: str | None = None  # slug of a Learn stage label
    question: int | None = None  # 1-based number of a Learn question
    alpha: float | None = None
    q: float | None = None
    r_alt: float | None = None
    bin_ft: int | None = None
    noise: str | None = None
    particles: int | None = None
    kernel: str | None = None
    kernel_sigma: float | None = None
    resampling: str | None = None
    resample_below: float | None = None
    thrust_error: float | None = None
    takeoff: str | None = None  # slug of a Take-off thrust label
    seed: int | None = None
    target: str | None = None  # icao24
    aircraft: str | None = None  # type code

    def given(self) -> dict[str, Any]:
        """The fields that are set."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}

    def merged(self, other: ViewState) -> ViewState:
        """This state with ``other``'s given fields over it."""
        return dataclasses.replace(self, **other.given())

    def without(self, *names: str) -> ViewState:
        return dataclasses.replace(self, **dict.fromkeys(names))


def _number(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError("not a finite number")
    return v


def _integer(text: str) -> int:
    v = _number(text)
    if v != int(v):
        raise ValueError("not a whole number")
    return int(v)


def _flag(text: str) -> bool:
    if text.lower() in ("1", "true", "yes", "on"):
        return True
    if text.lower() in ("0", "false", "no", "off"):
        return False
    raise ValueError("not 0 or 1")


def _name(text: str) -> str:
    if not _NAME.match(text):
        raise ValueError("not a short plain name")
    return text


# query key → (field, parse, write)
_KEYS: dict[str, tuple[str, Callable[[str], Any], Callable[[Any], str]]] = {
    "file": ("file", _name, str),
    "t": ("time_s", _integer, str),
    "play": ("playing", _flag, lambda v: "1" if v else "0"),
    "speed": ("speed", lambda s: _name(s.replace("x", "×")), lambda v: v.replace("×", "x")),
    "tab": ("tab", lambda s: slug(_name(s)), str),
    "lesson": ("lesson", lambda s: slug(_name(s)), str),
    "question": ("question", _integer, str),
    "alpha": ("alpha", _number, lambda v: f"{v:g}"),
    "q": ("q", _number, lambda v: f"{v:g}"),
    "r_alt": ("r_alt", _number, lambda v: f"{v:g}"),
    "bin": ("bin_ft", _integer, str),
    "noise": ("noise", lambda s: _name(s).lower(), str),
    "particles": ("particles", _integer, str),
    "kernel": ("kernel", lambda s: _name(s).lower(), str),
    "sigma": ("kernel_sigma", _number, lambda v: f"{v:g}"),
    "resampling": ("resampling", lambda s: _name(s).lower(), str),
    "ess": ("resample_below", _number, lambda v: f"{v:g}"),
    "sigma_t": ("thrust_error", _number, lambda v: f"{v:g}"),
    "takeoff": ("takeoff", lambda s: slug(_name(s)), str),
    "seed": ("seed", _integer, str),
    "target": ("target", lambda s: _name(s).lower(), str),
    "type": ("aircraft", lambda s: _name(s).upper(), str),
}
KEYS = tuple(_KEYS)
_KEY_OF = {f: k for k, (f, _, _) in _KEYS.items()}


def encode(state: ViewState, defaults: ViewState | None = None) -> str:
    """``state`` as a query (fields equal to ``defaults`` left out), in a fixed key order."""
    base = defaults.given() if defaults is not None else {}
    parts = []
    for key, (name, _, write) in _KEYS.items():
        v = getattr(state, name)
        if v is None or base.get(name) == v:
            continue
        parts.append(f"{key}={quote(write(v), safe=':')}")
    return "&".join(parts)


def decode(query: str) -> tuple[ViewState, list[str]]:
    """The state a query gives, and one message per value refused (an unknown key, a value of
    the wrong form, a key given twice); what could be read is kept."""
    errors: list[str] = []
    if len(query) > MAX_QUERY:
        return ViewState(), [f"the link's settings are {len(query):,} characters long (at most "
                             f"{MAX_QUERY:,}): none applied"]
    values: dict[str, Any] = {}
    seen: set[str] = set()
    for key, text in parse_qsl(query.lstrip("?"), keep_blank_values=True):
        shown = f"{key[:32]}={text[:32]}"
        if key not in _KEYS:
            errors.append(f"{shown}: unknown setting (known: {', '.join(KEYS)})")
            continue
        if key in seen:
            errors.append(f"{shown}: {key} given twice; the first kept")
            continue
        seen.add(key)
        name, parse, _ = _KEYS[key]
        try:
            values[name] = parse(text.strip())
        except (ValueError, OverflowError) as exc:
            errors.append(f"{shown}: {exc}")
    return ViewState(**values), errors


def key_of(field_name: str) -> str:
    """The query key of a field (as messages name it)."""
    return _KEY_OF[field_name]
