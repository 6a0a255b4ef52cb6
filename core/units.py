"""Unit constants. Boundaries use named units (``alt_ft``, ``tas_kt``); the maths works in SI."""

FT = 0.3048  # m per ft, exact
KT = 1852.0 / 3600.0  # m/s per kt, exact
NM = 1852.0  # m per nautical mile, exact
FPM = FT / 60.0  # m/s per ft/min
G0 = 9.80665  # m/s², ISO 2533 standard gravity
