"""Presets: named views an instructor keeps as small files and applies from a dropdown.

A preset is a TOML file of three keys::

    title = "Far reports, large α"
    view = "tab=learn&lesson=wind-s-and-k&alpha=3"
    note = "R = R_alt + α·d (eq. 10): far reports get a small gain."

``view`` is a deep link's query (:mod:`viz_app.server.view_state`); ``note`` (optional) is shown
when the preset is applied. The app ships ``viz_app/server/presets/*.toml``; ``--presets DIR`` adds
the ``*.toml`` files of DIR (a title already taken replaces the shipped one). A file that cannot be
read stops the start with a one-line error naming it; a value that does not fit the file being shown
(a time past its end) is refused when applied, with a notice."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from core import NotReadable, ParameterError, read_regular
from viz_app.server.view_state import ViewState, decode

SHIPPED = Path(__file__).resolve().parent / "presets"
MAX_BYTES = 16_384


@dataclass(frozen=True)
class Preset:
    title: str
    view: ViewState
    note: str = ""
    source: str = ""


def read_preset(path: Path) -> Preset:
    """One preset file; ParameterError naming the file and what is wrong."""
    where = f"preset {path}"
    try:  # a regular file, read to its cap (stat() says 0 bytes for /dev/zero or a FIFO)
        data = tomllib.loads(read_regular(path, MAX_BYTES).decode("utf-8"))
    except NotReadable as exc:
        raise ParameterError(f"{where}: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{where}: cannot be read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{where}: not TOML ({exc})") from None
    unknown = set(data) - {"title", "view", "note"}
    if unknown:
        raise ParameterError(f"{where}: unknown key {sorted(unknown)[0]!r} (title, view, note)")
    title, view, note = data.get("title"), data.get("view"), data.get("note", "")
    if not isinstance(title, str) or not title.strip() or len(title) > 80:
        raise ParameterError(f"{where}: 'title' must be a text of 1 to 80 characters")
    if not isinstance(view, str) or not isinstance(note, str):
        raise ParameterError(f"{where}: 'view' and 'note' must be texts")
    state, errors = decode(view)
    if errors:
        raise ParameterError(f"{where}: view: {errors[0]}")
    if not state.given():
        raise ParameterError(f"{where}: view sets nothing")
    return Preset(title.strip(), state, note.strip(), str(path))


def load_presets(folder: Path | None = None) -> dict[str, Preset]:
    """title → preset: the shipped ones, then ``folder``'s (ParameterError for a bad one)."""
    out: dict[str, Preset] = {}
    if folder is not None and not folder.is_dir():
        raise ParameterError(f"--presets {folder}: not a folder")
    for d in (SHIPPED, folder):
        if d is None:
            continue
        for path in sorted(d.glob("*.toml")):
            p = read_preset(path)
            out[p.title] = p
    return out
