"""How a CSV file is laid out: its field separator and decimal mark (a comma-separated file,
or a spreadsheet export of a locale that writes ``52,3`` with ``;`` between fields), and the
file line of each row pandas reads."""

from __future__ import annotations

import re

import numpy as np

SEPARATORS = (",", ";", "\t")
_DECIMAL_COMMA = re.compile(r"(^|;)-?\d+,\d+(;|$)")


def dialect(data: bytes, min_fields: int) -> tuple[str, str]:
    """(separator, decimal mark): a comma and a point, unless the header has no comma and
    semicolons or tabs split it into at least ``min_fields`` names; with semicolons, a first
    row of numbers written ``52,3`` means decimal commas."""
    lines = data[:1 << 20].decode("utf-8-sig", errors="replace").splitlines()
    header = lines[0] if lines else ""
    if "," in header:
        return ",", "."
    sep = next((s for s in SEPARATORS[1:] if len(header.split(s)) >= min_fields), ",")
    first = next((line for line in lines[1:] if line.strip()), "")
    return sep, "," if sep == ";" and _DECIMAL_COMMA.search(first) else "."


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
