"""Option types shared by the commands' parsers (``type=`` of argparse)."""

from __future__ import annotations

import argparse


def positive_int(text: str, upper: int) -> int:
    """A whole number of 1 to ``upper``; ArgumentTypeError (argparse's one line) otherwise."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= upper:
        raise argparse.ArgumentTypeError(f"{text!r}: give a whole number of 1 to {upper:,}")
    return n
