"""One table of the numeric limits of every option and control, and of the input files.

The settings objects check their fields against it when they are made
(:class:`core.wind.WindSettings`, :class:`core.mass.MassSettings`: :func:`check_fields`), and
both the command line and the app make their settings that way, so a value the app refuses is
one the CLI refuses too, with the same words. The command-line parsers also take their
``type=`` from it (``LIMITS["alpha"].parse``). The docs list them (``python -m core.limits``
prints the table).

Input-file caps (:data:`FILE_CAPS`) are checked before memory is spent on the file; each can be
changed with an environment variable of the same name (``VIZ_APP_MAX_ROWS=20000000``).
"""

from __future__ import annotations

import argparse
import math
import numbers
import os
from dataclasses import dataclass

from core.errors import ParameterError


def _fmt(x: float) -> str:
    return f"{int(x):,}" if float(x).is_integer() and abs(x) >= 1e4 else f"{x:g}"


@dataclass(frozen=True)
class Limit:
    """The range of one numeric option: lo..hi (``lo_open``: strictly above lo), in ``unit``."""

    option: str  # as the CLI spells it
    lo: float
    hi: float
    unit: str
    what: str
    integer: bool = False
    lo_open: bool = False

    def describe(self) -> str:
        unit = f" {self.unit}" if self.unit != "-" else ""
        if self.lo_open:
            return f"above {_fmt(self.lo)}, up to {_fmt(self.hi)}{unit}"
        return f"{_fmt(self.lo)} to {_fmt(self.hi)}{unit}"

    def problem(self, value: object) -> str | None:
        """Why ``value`` is refused (without the option's name), or None."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or not math.isfinite(float(value)):  # numpy's numbers are Real too
            return f"{value}: not a number ({self.what} must be {self.describe()})"
        x = float(value)
        if self.integer and x != int(x):
            return f"{x:g}: not a whole number ({self.what} must be {self.describe()})"
        below = x <= self.lo if self.lo_open else x < self.lo
        if below or x > self.hi:
            return f"{x:g}: out of range ({self.what} must be {self.describe()})"
        return None

    def check(self, value: object, where: str | None = None) -> float:
        """``value`` when inside the range; else :class:`ParameterError` naming the range."""
        why = self.problem(value)
        if why is not None or not isinstance(value, numbers.Real):
            raise ParameterError(f"{where or self.option} {why}")
        return int(float(value)) if self.integer else float(value)

    def parse(self, text: str) -> float:
        """argparse ``type=``: the text as a number in range (whole numbers accept ``1e5``)."""
        try:
            value: float = float(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(
                f"{text!r}: not a number ({self.what} must be {self.describe()})") from None
        why = self.problem(value)
        if why is not None:
            raise argparse.ArgumentTypeError(why)
        return int(value) if self.integer else value

    def __call__(self, text: str) -> float:
        return self.parse(text)


def _limits(*items: Limit) -> dict[str, Limit]:
    return {item.option.lstrip("-").replace("-", "_").replace(" ", "_"): item for item in items}


LIMITS: dict[str, Limit] = _limits(
    # wind-profile Kalman filter
    Limit("--alpha", 0.0, 1000.0, "(m/s)²/NM", "α, eq. 10"),
    Limit("--q", 0.0, 100.0, "(m/s)²/s", "Q, eq. 12"),
    # R_alt > 0 keeps S = C P Cᵀ + R positive definite (eq. 13) for every observation
    Limit("--r-alt", 0.0, 10000.0, "(m/s)²", "R_alt, eq. 10", lo_open=True),
    Limit("--bin-ft", 50.0, 5000.0, "ft", "the altitude bin width"),
    Limit("--top-ft", 1000.0, 60000.0, "ft", "the top of the profile"),
    Limit("--max-distance-nm", 0.0, 500.0, "NM", "the largest distance of a used report",
          lo_open=True),
    Limit("--profile-every", 1.0, 86400.0, "s", "the JSON profile interval"),
    Limit("nominal V0", 0.0, 150.0, "m/s", "the nominal wind speed"),
    Limit("nominal h0", 1.0, 60000.0, "ft", "the nominal wind's altitude"),
    Limit("nominal direction", -360.0, 360.0, "deg", "the nominal wind direction"),
    # particle filter
    Limit("--particles", 2, 10_000_000, "-", "the particle count", integer=True),
    Limit("--seed", 0, 2**32 - 1, "-", "the seed", integer=True),
    Limit("--kernel-sigma", 0.0, 1000.0, "kg", "the kernel σ on the mass", lo_open=True),
    Limit("--thrust-error", 0.0, 0.5, "-", "σ_T, the thrust model's relative error"),
    Limit("--piece-thrust-error", 0.0, 0.5, "-", "the thrust error of each climb piece"),
    Limit("--segment", 0.0, 4102444800.0, "s", "a segment time (unix s or s since the "
          "aircraft's first report)"),
    # simulator
    Limit("--mass", 1000.0, 700000.0, "kg", "the simulated mass"),
    Limit("--eta", 0.0, 1.5, "-", "the simulated thrust setting", lo_open=True),
    Limit("--duration", 1, 7200, "s", "the simulated climb's duration", integer=True),
    # server
    Limit("--port", 1, 65535, "-", "the port", integer=True),
    Limit("time", -1e9, 1e9, "s", "the playback time"),  # hi/lo narrowed to the file's span
)

def check_fields(settings: object, fields: dict[str, str]) -> None:
    """Each ``settings.<field>`` inside ``LIMITS[<limit>]`` (``fields``: field → limit; a field
    that is None is not checked); :class:`ParameterError` naming the field otherwise."""
    for field, limit in fields.items():
        value = getattr(settings, field)
        if value is not None:
            LIMITS[limit].check(value, field)


# The filter keeps P of every second with reports: memory grows with the square of the bins.
MAX_BINS = 100


def check_bins(bin_ft: float, top_ft: float) -> None:
    n = math.floor(top_ft / bin_ft + 1e-9) + 1
    if n > MAX_BINS:
        raise ParameterError(f"--top-ft {top_ft:g} with --bin-ft {bin_ft:g} gives {n} altitude "
                             f"bins; at most {MAX_BINS} (widen the bins or lower the top)")


# What each particle costs while the filter runs (states, weights, the resampled copy and the
# proposals' temporaries). Measured with ``viz-app estimate`` on a 40 s climb: 10⁶ particles
# peaked 161 MB above 10⁵ (about 180 bytes a particle); with a margin:
BYTES_PER_PARTICLE = 220


def available_memory_bytes() -> int:
    """MemAvailable of /proc/meminfo, else the physical memory (bytes)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_particles(n: int, where: str = "--particles") -> int:
    """``n`` when in the table's range and within half of the available memory."""
    n = int(LIMITS["particles"].check(n, where))
    fits = available_memory_bytes() // 2 // BYTES_PER_PARTICLE
    if n > fits:
        raise ParameterError(f"{where} {n:,}: does not fit in this machine's free memory; "
                             f"at most {fits:,} particles would")
    return n


@dataclass(frozen=True)
class FileCap:
    name: str  # environment variable that overrides it
    default: int
    unit: str
    what: str

    @property
    def value(self) -> int:
        text = os.environ.get(self.name)
        if text is None:
            return self.default
        try:
            value = int(float(text))
        except ValueError:
            raise ParameterError(f"{self.name}={text!r}: expected a whole number") from None
        if value < 1:
            raise ParameterError(f"{self.name}={text!r}: must be positive")
        return value


FILE_CAPS: dict[str, FileCap] = {c.name: c for c in (
    FileCap("VIZ_APP_MAX_BYTES", 4 << 30, "bytes", "size of a flight file after gunzip"),
    FileCap("VIZ_APP_MAX_UPLOAD_BYTES", 64 << 20, "bytes", "size of a file uploaded in the app "
            "(as sent and after gunzip)"),
    FileCap("VIZ_APP_MAX_ROWS", 20_000_000, "rows", "rows of a flight file"),
    FileCap("VIZ_APP_MAX_LINE_BYTES", 1 << 20, "bytes", "length of one line of a flight file"),
    FileCap("VIZ_APP_MAX_COLUMNS", 200, "columns", "columns of a flight file"),
    FileCap("VIZ_APP_MAX_JSON_DEPTH", 8, "levels", "nesting of a JSON-lines record"),
)}


def file_cap(name: str) -> int:
    return FILE_CAPS[name].value


# Timestamps: unix seconds from 1970 to 2100; larger numbers are read as ms or µs (and said).
UNIX_S_MAX = 4102444800.0  # 2100-01-01


def markdown_table() -> str:
    """The table of docs/data.md of limits."""
    rows = ["| option | range | meaning |", "|---|---|---|"]
    rows += [f"| `{lim.option}` | {lim.describe()} | {lim.what} |" for lim in LIMITS.values()
             if lim.option != "time"]
    rows += [f"| `{c.name}` | up to {c.default:,} {c.unit} | {c.what} |"
             for c in FILE_CAPS.values()]
    return "\n".join(rows)


if __name__ == "__main__":
    print(markdown_table())


# The memory budget of ``viz-app estimate``: resident memory at its peak, for any input of
# ``rows`` rows (the readers, the wind filter and the target search keep to it; the mass
# filter's particles, about BYTES_PER_PARTICLE each, are within it at the default count).
# benchmarks/bench_large_input.py measures it on files of several shapes.
MEMORY_BUDGET_PER_MILLION_ROWS = 1.5e9
# What the row-proportional stages may take per row (the rest of the budget: the imports,
# about 190 MB, and a million particles, about 220 MB); tests/core/test_memory_budget.py.
BYTES_PER_ROW = 1000


def memory_budget_bytes(rows: int) -> float:
    """1.5 GB up to 10⁶ rows, linear above."""
    return MEMORY_BUDGET_PER_MILLION_ROWS * max(1.0, rows / 1e6)
