"""How a CSV file is laid out: its field separator and decimal mark (a comma-separated file,
or a spreadsheet export of a locale that writes ``52,3`` with ``;`` between fields), and the
file line of each row pandas reads."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

SEPARATORS = (",", ";", "\t")
_DECIMAL_COMMA = re.compile(r"(^|;)-?\d+,\d+(;|$)")


@dataclass(frozen=True)
class Layout:
    """A CSV file's header line, its first row (line number, text; None: no row in the first
    MiB), field separator and decimal mark."""

    header: str
    first_row: tuple[int, str] | None
    sep: str
    decimal: str


def layout(data: bytes, min_fields: int) -> Layout:
    """The file's :class:`Layout`, read once from its start. The separator is a comma unless
    the header has none and semicolons or tabs split it into at least ``min_fields`` names;
    with semicolons, a first row of numbers written ``52,3`` means decimal commas."""
    end = data.find(b"\n")
    header = (data if end < 0 else data[:end]).decode("utf-8-sig", errors="replace")
    header = header.rstrip("\r")
    rest = b"" if end < 0 else data[end + 1:end + 1 + (1 << 20)]
    lines = rest.decode("utf-8", errors="replace").split("\n")
    first = next(((i, ln.rstrip("\r")) for i, ln in enumerate(lines, start=2) if ln.strip()),
                 None)
    if "," in header:
        return Layout(header, first, ",", ".")
    sep = next((s for s in SEPARATORS[1:] if len(header.split(s)) >= min_fields), ",")
    comma = sep == ";" and first is not None and bool(_DECIMAL_COMMA.search(first[1]))
    return Layout(header, first, sep, "," if comma else ".")


def row_lines(data: bytes, rows: int, skipped: list[int]) -> np.ndarray:
    """The file line (1-based; the header is line 1) of each row pandas read: blank lines and
    the ``skipped`` ones are not rows. (A quoted field over several lines is not followed:
    its rows are then numbered as if each took one line.)"""
    if b"\n\n" in data or b"\n\r\n" in data:  # blank lines: find them
        text = np.frombuffer(data, dtype=np.uint8)
        ends = np.flatnonzero(text == 10)
        starts = np.r_[0, ends + 1]
        stops = np.r_[ends, len(text)]
        length = stops - starts
        blank = (length == 0) | ((length == 1) & (text[np.minimum(starts, len(text) - 1)] == 13))
        lines = np.flatnonzero(~blank)[1:] + 1  # after the header
    else:
        lines = np.arange(2, rows + len(skipped) + 2)
    if skipped:
        lines = lines[~np.isin(lines, skipped)]
    return lines[:rows] if len(lines) >= rows else np.arange(2, rows + 2)
