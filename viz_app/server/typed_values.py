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
as the tabs' own check (:func:`viz_app.shared.guard.outside`). A value no control of the page
could send (:func:`not_offered`: a choice a dropdown does not offer, a checkbox's non-boolean)
and an update of anything but a value (``max``, ``disabled``: a browser never sends those) are
refused the same way.
"""

from __future__ import annotations

import math
from typing import Any

from viz_app.shared.guard import outside


def not_offered(handle: Any, value: Any) -> str | None:
    """Why ``value`` is not one a browser could send ``handle`` (a dropdown's or button
    group's choice it does not offer, a checkbox's non-boolean, a text box's non-text), or
    None. A browser sends only these; anything else comes from a client of its own."""
    current = getattr(handle, "value", None)
    options = getattr(handle, "options", None)
    label = getattr(handle, "label", "control")
    if isinstance(options, tuple) and options and isinstance(current, str):
        return None if value in options else f"{label} = {value!r} is not one of its choices"
    if isinstance(current, bool):
        return None if isinstance(value, bool) else f"{label} = {value!r} is not true or false"
    if isinstance(current, str):
        return None if isinstance(value, str) else f"{label} = {value!r} is not text"
    return None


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
