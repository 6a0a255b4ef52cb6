"""Which aircraft of a file the mass filter takes: the longest usable climb, in one pass.

The rule is ``core.mass.segment``'s (``usable_seconds``, ``longest_run``, its constants), applied
to every aircraft at once instead of one ``per_second`` table per aircraft (which cost ~11 ms an
aircraft: 2.7 s on a 240-aircraft, 10-hour file). The seconds of all aircraft are laid end to
end, each aircraft's block followed by ``_PAD`` NaN seconds, so that the ±5-s shift of the track
test and the 11-s rolling median of the climb test never reach into the next aircraft.

The same floating-point operations as the per-aircraft path are done per element (same
interpolation weights, same rolling median), so the lengths are equal to it, which the tests
check on the bundled samples and on generated traffic. One difference in round-off: the track
is unwrapped over the whole concatenation, so an aircraft's track can carry a multiple of 360°
from the aircraft before it; only differences of tracks 10 s apart are compared (to 5°).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from core.errors import ParameterError
from core.flight import Flight
from core.mass.performance import Performance, performance
from core.mass.segment import (
    MAX_GAP_S,
    MAX_TURN_DEG_S,
    MIN_AGL_FT,
    MIN_CLIMB_FPM,
    MIN_LENGTH_S,
    NotApplicable,
    file_type,
)
from core.timegrid import EMPTY_GAP_S
from core.units import FPM, FT, KT

_PAD = 5  # NaN seconds after each aircraft: the half-width of the track and median windows


class _Seconds:
    """The 1 Hz grids of all aircraft, end to end with ``_PAD`` NaN seconds between them."""

    def __init__(self, codes: np.ndarray, t: np.ndarray, n_aircraft: int) -> None:
        # reports sorted by (aircraft, time), stable: the per-aircraft path's mergesort
        order = np.lexsort((t, codes))
        self.order, self.codes, self.t = order, codes[order], t[order]
        # each aircraft's grid is timegrid.seconds_grid of its reports: whole seconds, except
        # that a gap longer than EMPTY_GAP_S keeps one second (no allocation per second of
        # the span between a stray report and the rest)
        t_ok = self.t
        new_piece = np.ones(t_ok.size, dtype=bool)
        new_piece[1:] = (self.codes[1:] != self.codes[:-1]) | (np.diff(t_ok) > EMPTY_GAP_S)
        head = np.flatnonzero(new_piece)
        tail = np.r_[head[1:] - 1, t_ok.size - 1].astype(np.int64)
        piece_ac = self.codes[head]
        piece_first = np.ceil(t_ok[head])
        piece_len = np.maximum(np.floor(t_ok[tail]) - piece_first + 1.0, 0.0).astype(np.int64)
        followed = np.zeros(head.size, dtype=bool)
        followed[:-1] = piece_ac[1:] == piece_ac[:-1]
        piece_len += followed  # the gap's one second, after the piece
        length = np.bincount(piece_ac, weights=piece_len, minlength=n_aircraft).astype(np.int64)
        self.length = length
        self.block = np.concatenate([[0], np.cumsum(length + _PAD)])  # block starts
        size = int(self.block[-1])
        self.size = size
        self.aircraft = np.full(size, -1, dtype=np.int64)  # -1: padding
        self.grid = np.full(size, np.nan)
        # a piece's place in its aircraft's block: the lengths of the pieces before it
        before = np.cumsum(piece_len) - piece_len
        first_of_ac = np.searchsorted(piece_ac, piece_ac)  # pieces are sorted by aircraft
        piece_at = self.block[piece_ac] + before - before[first_of_ac]
        of_piece = np.repeat(np.arange(head.size), piece_len)
        offset = np.arange(of_piece.size) - np.repeat(before, piece_len)
        rows = piece_at[of_piece] + offset
        for_row = piece_ac[of_piece]
        self.rows = rows  # positions of the real seconds
        self.aircraft[rows] = for_row
        self.grid[rows] = piece_first[of_piece] + offset
        # integer search keys: aircraft·span + second (exact for any timestamps)
        base = np.floor(np.nanmin(self.t)) if self.t.size else 0.0
        self.base = base
        self.span = int(np.nanmax(self.t) - base) + 2 if self.t.size else 2
        self.grid_key = np.zeros(size, dtype=np.int64)
        self.grid_key[rows] = for_row * self.span + (self.grid[rows] - base).astype(np.int64)

    def interp(self, *columns: np.ndarray) -> list[np.ndarray]:
        """``segment._interp`` of every aircraft at once (values in report order), per column.

        Columns known in the same reports share one search.
        """
        out: list[np.ndarray] = []
        done: list[tuple[np.ndarray, tuple[np.ndarray, ...]]] = []
        for values in columns:
            v = values[self.order]
            ok = np.isfinite(self.t) & np.isfinite(v)
            brackets = next((b for mask, b in done if np.array_equal(mask, ok)), None)
            if brackets is None:
                brackets = self._brackets(ok)
                done.append((ok, brackets))
            out.append(self._blend(v[ok], *brackets))
        return out

    def _brackets(self, ok: np.ndarray) -> tuple[np.ndarray, ...]:
        """Per second, the reports before and after it among ``ok``: (keep, b, a, rows)."""
        codes, t = self.codes[ok], self.t[ok]
        keep = np.ones(t.size, dtype=bool)  # first of equal (aircraft, time), as np.unique
        keep[1:] = (codes[1:] != codes[:-1]) | (t[1:] != t[:-1])
        codes, t = codes[keep], t[keep]
        if t.size == 0:
            return keep, t, np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
        # t ≤ s ⟺ ⌈t⌉ ≤ s and t ≥ s ⟺ ⌊t⌋ ≥ s for a whole second s: integer keys, same indices
        up = codes * self.span + (np.ceil(t) - self.base).astype(np.int64)
        down = codes * self.span + (np.floor(t) - self.base).astype(np.int64)
        rows, key = self.rows, self.grid_key[self.rows]
        ac = self.aircraft[rows]
        before = np.searchsorted(up, key, side="right") - 1
        after = np.searchsorted(down, key, side="left")
        good = (before >= 0) & (after < t.size)
        good[good] &= (codes[before[good]] == ac[good]) & (codes[after[good]] == ac[good])
        return keep, t, before[good], after[good], rows[good]

    def _blend(self, v: np.ndarray, keep: np.ndarray, t: np.ndarray, b: np.ndarray,
               a: np.ndarray, rows: np.ndarray) -> np.ndarray:
        out = np.full(self.size, np.nan)
        if b.size == 0:
            return out
        v = v[keep]
        grid = self.grid[rows]
        gap = t[a] - t[b]
        w = np.where(gap > 0, (grid - t[b]) / np.where(gap > 0, gap, 1.0), 0.0)
        value = v[b] + w * (v[a] - v[b])
        near = gap <= MAX_GAP_S
        out[rows[near]] = value[near]
        return out

    def gradient(self, z: np.ndarray) -> np.ndarray:
        """``np.gradient`` within each aircraft's block (NaN for a block of one second)."""
        out = np.full(self.size, np.nan)
        inner = (z[2:] - z[:-2]) / 2.0
        out[1:-1] = inner
        starts, length = self.block[:-1], self.length
        two = length > 1
        s, e = starts[two], starts[two] + length[two] - 1
        out[s] = z[s + 1] - z[s]
        out[e] = z[e] - z[e - 1]
        out[starts[length == 1]] = np.nan
        return out

    def min_per_aircraft(self, x: np.ndarray) -> np.ndarray:
        """nanmin of each aircraft's seconds (NaN where none is finite)."""
        ac = self.aircraft[self.rows]
        return pd.Series(x[self.rows]).groupby(ac).min().reindex(
            np.arange(self.length.size)).to_numpy()


def climb_lengths(flight: Flight) -> dict[str, int]:
    """Per aircraft (file order), seconds of its automatic segment before the MAX_LENGTH_S cut.

    0 where the longest usable run is shorter than MIN_LENGTH_S, as in ``segment.auto_window``.
    """
    frame = flight.frame
    codes, names = pd.factorize(frame["icao24"], sort=False)
    n = len(names)
    if n == 0:
        return {}
    def col(c: str) -> np.ndarray:
        return frame[c].to_numpy(dtype=float)

    sec = _Seconds(codes.astype(np.int64), col("timestamp"), n)
    lat, lon, alt = sec.interp(col("latitude"), col("longitude"), col("altitude"))
    z = alt * FT
    gs, trk = col("groundspeed") * KT, np.radians(col("track"))
    vgx, vgy = sec.interp(gs * np.sin(trk), gs * np.cos(trk))
    # v_z: reported vertical rate where the aircraft has any, else differentiated altitude
    vr = col("vertical_rate")
    has_vr = pd.Series(np.isfinite(vr)).groupby(codes).any().to_numpy()
    (vz,) = sec.interp(vr * FPM)
    from_alt = np.zeros(sec.size, dtype=bool)
    from_alt[sec.rows] = ~has_vr[sec.aircraft[sec.rows]]
    vz[from_alt] = sec.gradient(z)[from_alt]
    # segment.usable_seconds, every aircraft at once
    lowest = sec.min_per_aircraft(alt)
    ground = np.where(lowest < 5000.0, lowest, 0.0)
    floor_ft = np.full(sec.size, np.nan)
    floor_ft[sec.rows] = ground[sec.aircraft[sec.rows]] + MIN_AGL_FT
    high = alt >= floor_ft
    vz_fpm = pd.Series(vz / FPM).rolling(11, center=True, min_periods=5).median()
    climbing = vz_fpm.to_numpy() >= MIN_CLIMB_FPM
    track = np.degrees(np.arctan2(vgx, vgy))
    ok_trk = np.isfinite(track)
    unwrapped = np.full(sec.size, np.nan)
    if ok_trk.any():
        unwrapped[ok_trk] = np.degrees(np.unwrap(np.radians(track[ok_trk])))
    ahead = np.full(sec.size, np.nan)
    behind = np.full(sec.size, np.nan)
    ahead[:-5], behind[5:] = unwrapped[5:], unwrapped[:-5]
    straight = np.abs(ahead - behind) <= MAX_TURN_DEG_S * 10.0
    observed = np.isfinite(np.column_stack([lat, lon, z, vgx, vgy])).all(axis=1)
    usable = high & climbing & straight & observed
    # the longest run per aircraft: runs end at the padding, which is never usable
    d = np.diff(np.concatenate([[False], usable, [False]]).astype(np.int8))
    starts, stops = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    longest = np.zeros(n, dtype=np.int64)
    np.maximum.at(longest, sec.aircraft[starts], stops - starts)
    longest[longest < MIN_LENGTH_S] = 0
    return {str(name): int(k) for name, k in zip(names, longest, strict=True)}


def pick_target(flight: Flight) -> str | None:
    """The aircraft with the longest usable climb (ties: first in the file) among those whose
    file type the mass filter models, else among all; None if none. The types are asked in
    order of climb length until one is modelled."""
    lengths = {a: k for a, k in climb_lengths(flight).items() if k > 0}
    if not lengths:
        return None
    by_length = sorted(lengths, key=lambda a: -lengths[a])  # stable: ties stay in file order
    return next((a for a in by_length if (t := file_type(flight, a)) and can_model(t)),
                by_length[0])


def can_model(typecode: str) -> bool:
    """Whether :func:`core.mass.performance.performance` models ``typecode`` (openap lists it,
    with every table)."""
    try:
        performance(typecode)
    except ParameterError:
        return False
    return True


def model_of(target: str, typecode: str, given: bool) -> Performance:
    """The performance model of ``typecode``: the user's (``given``) or the file's type of
    ``target``. A file type the filter cannot model means no mass estimate (NotApplicable),
    not an error; the user's own choice is one (ParameterError)."""
    try:
        return performance(typecode)
    except ParameterError:
        if given:
            raise
        raise NotApplicable(f"the file's type of {target}, {typecode}, is not one the mass "
                            f"filter can model (openap lacks its data): give --aircraft TYPE, "
                            f"a similar type") from None


def check_target(flight: Flight, target: str) -> str:
    """``target`` as the file writes addresses (lower case), or ParameterError naming the
    aircraft there."""
    icao = target.strip().lower()
    if icao not in flight.aircraft:
        raise ParameterError(f"--target {icao} not in the file; aircraft there: "
                             + ", ".join(flight.aircraft[:20]))
    return icao
