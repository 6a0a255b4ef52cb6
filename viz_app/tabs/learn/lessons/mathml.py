"""A few MathML builders for the Learn tab (viser's markdown has no LaTeX; Chromium renders MathML).

Every function returns a well-formed XML fragment (text is escaped), so a whole ``<math>`` element
parses with ``xml.etree``. Tokens: :func:`mi` identifier, :func:`mn` number, :func:`mo` operator.
"""

from __future__ import annotations

from collections.abc import Sequence
from xml.sax.saxutils import escape

import numpy as np

NS = "http://www.w3.org/1998/Math/MathML"


def mi(name: str, normal: bool = False) -> str:
    """An identifier; ``normal`` for upright multi-letter names (diag, exp)."""
    variant = ' mathvariant="normal"' if normal else ""
    return f"<mi{variant}>{escape(name)}</mi>"


def mn(value: float | int | str, digits: int = 3) -> str:
    """A number, ``digits`` significant figures (a minus sign as a separate operator)."""
    text = value if isinstance(value, str) else fmt(value, digits)
    if text.startswith("-"):
        return f"<mo>−</mo><mn>{escape(text[1:])}</mn>"
    return f"<mn>{escape(text)}</mn>"


def mo(op: str) -> str:
    return f"<mo>{escape(op)}</mo>"


def mtext(text: str) -> str:
    return f"<mtext>{escape(text)}</mtext>"


def row(*parts: str) -> str:
    return "<mrow>" + "".join(parts) + "</mrow>"


def sub(base: str, index: str) -> str:
    return f"<msub>{_one(base)}{_one(index)}</msub>"


def sup(base: str, exponent: str) -> str:
    return f"<msup>{_one(base)}{_one(exponent)}</msup>"


def subsup(base: str, index: str, exponent: str) -> str:
    return f"<msubsup>{_one(base)}{_one(index)}{_one(exponent)}</msubsup>"


def frac(num: str, den: str) -> str:
    return f"<mfrac>{_one(num)}{_one(den)}</mfrac>"


def sqrt(inner: str) -> str:
    return f"<msqrt>{inner}</msqrt>"


def paren(inner: str, left: str = "(", right: str = ")") -> str:
    return row(mo(left), inner, mo(right))


def hat(inner: str) -> str:
    return f'<mover accent="true">{_one(inner)}<mo>^</mo></mover>'


def vec(inner: str) -> str:
    return f'<mover accent="true">{_one(inner)}<mo>→</mo></mover>'


def matrix(rows: Sequence[Sequence[str]], brackets: tuple[str, str] = ("[", "]")) -> str:
    """A bracketed table of MathML cells."""
    body = "".join("<mtr>" + "".join(f"<mtd>{c}</mtd>" for c in r) + "</mtr>" for r in rows)
    return row(mo(brackets[0]), f"<mtable>{body}</mtable>", mo(brackets[1]))


def number_matrix(a: np.ndarray, digits: int = 3) -> str:
    """A numeric vector (as a row) or matrix."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    return matrix([[mn(v, digits) for v in r] for r in a])


def math(*parts: str, block: bool = False, label: str | None = None) -> str:
    """A ``<math>`` element; ``label`` (e.g. "(12)") is appended as the equation number."""
    # a block equation keeps a gap to the next one (two in a row touched in Chromium)
    display = ' display="block" style="margin: 0.6em 0"' if block else ""
    tail = [mspace(), mtext(label)] if label else []
    return f'<math xmlns="{NS}"{display}>' + row(*parts, *tail) + "</math>"


def mspace(em: float = 1.5) -> str:
    return f'<mspace width="{em}em"/>'


def fmt(value: float, digits: int = 3) -> str:
    """A readable number: ``digits`` significant figures, no exponent for usual magnitudes."""
    v = float(value)
    if not np.isfinite(v):
        return "nan" if np.isnan(v) else ("∞" if v > 0 else "-∞")
    if v == 0.0:
        return "0"
    if 1e-4 <= abs(v) < 1e6:
        decimals = max(0, digits - 1 - int(np.floor(np.log10(abs(v)))))
        text = f"{v:.{decimals}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
        return text
    return f"{v:.{digits - 1}e}"


def _one(x: str) -> str:
    """A single MathML child (a fragment of several tokens is wrapped in <mrow>)."""
    return x if _is_single(x) else row(x)


def _is_single(x: str) -> bool:
    # cheap test: one element iff the first closing tag of depth 0 ends the string
    depth, i = 0, 0
    while i < len(x):
        if x.startswith("</", i):
            depth -= 1
            i = x.index(">", i) + 1
            if depth == 0 and i < len(x):
                return False
        elif x[i] == "<":
            end = x.index(">", i)
            if x[end - 1] != "/":
                depth += 1
            elif depth == 0 and end + 1 < len(x):
                return False
            i = end + 1
        else:
            if depth == 0:
                return False
            i += 1
    return True
