"""A value typed into a box outside the control's range, refused before viser stores it.

viser's slider and number boxes let a person type any number (and a client can send one); viser
stores it and runs the control's callbacks, which then had to find it out of range themselves:
the Wind and Mass tabs refused it, but a Learn slider left "lesson failed" and a traceback in
the server log and kept the value. Every ``value`` a browser sends to a control with a ``min``
or ``max`` (sliders, number boxes, multi-sliders, vectors) is checked with :func:`out_of_range`
before viser's own handler (:mod:`viz_app.server.checked_gui`): a number outside the range (or
not a number, NaN included) is never stored, the box is put back to the value the control keeps,
and the tab gets the one-line reason with the range through its guard's refusal
(:meth:`viz_app.shared.guard.Guard.refuse`: a line in the log, no traceback), the same wording
as the tabs' own check (:func:`viz_app.shared.guard.outside`).
"""

from __future__ import annotations

import math
from typing import Any

from viz_app.shared.guard import outside


def out_of_range(handle: Any, value: Any) -> str | None:
    """Why ``value`` does not fit ``handle``'s range (its label and range named), or None
    (also for a control without a range)."""
    lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
    if lo is None and hi is None:
        return None
    current = handle.value
    many = isinstance(current, tuple)
    values = list(value) if many and isinstance(value, (list, tuple)) else [value]
    if many and len(values) != len(current):
        return f"{handle.label} = {value!r}: expected {len(current)} numbers"
    kind = type(current[0]) if many and current else type(current)
    for i, v in enumerate(values):
        try:
            x = kind(v) if kind in (int, float) else float(v)
        except (TypeError, ValueError, OverflowError):
            return f"{handle.label} = {v!r} is not a number"
        low = lo[i] if isinstance(lo, tuple) else lo
        high = hi[i] if isinstance(hi, tuple) else hi
        if (isinstance(x, float) and math.isnan(x)) or (low is not None and x < low) \
                or (high is not None and x > high):
            return outside(handle.label, x, low, high)
    return None
