"""Reading a flight file's bytes and parsing them into a raw table, with the limits applied
before memory is spent (see :mod:`core.flight` for the formats, ``core.limits.FILE_CAPS``).

Only regular files are read (a folder, a FIFO or a device is refused without blocking); a gzip
file is expanded in pieces and refused as soon as it passes the byte cap; rows are counted and
the header's columns checked before parsing; CSV is parsed in pieces, its text columns as
categories; JSON must be JSON lines, not an array, and not nested deeper than the cap.
"""

from __future__ import annotations

import csv
import io
import os
import re
import stat
import warnings
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
from pandas.api.types import union_categoricals

from core.csv_layout import Layout, layout, row_lines
from core.errors import FlightDataError
from core.limits import file_cap
from core.regular_file import file_kind

REQUIRED = ("timestamp", "icao24", "latitude", "longitude", "altitude")
HEX_FIELD = re.compile(r"[0-9A-Fa-f]{6}|[0-9A-Fa-f]{14}|[0-9A-Fa-f]{28}")  # icao24 or a frame
FRAME_COLUMNS = ("frame", "rawmsg", "msg", "hex", "raw")


READ_CHUNK = 1 << 24
GUNZIP_PIECE = 1 << 20  # text expanded per step: a cap is checked every MiB


def read_bytes(path: Path, byte_cap: str = "VIZ_APP_MAX_BYTES") -> bytes:
    """The file's bytes (gunzipped), refused before reading when it is not a regular file or
    over the caps of :data:`core.limits.FILE_CAPS` (``byte_cap``: a further byte cap), and
    while reading as soon as a cap is passed (:class:`_Intake`)."""
    max_bytes, cap = file_cap("VIZ_APP_MAX_BYTES"), "VIZ_APP_MAX_BYTES"
    if file_cap(byte_cap) < max_bytes:
        max_bytes, cap = file_cap(byte_cap), byte_cap
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise FlightDataError(path, "file not found") from None
    except IsADirectoryError:
        raise FlightDataError(path, "is a folder, not a flight file") from None
    except OSError as exc:
        raise FlightDataError(path, f"cannot read ({exc.strerror})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        if stat.S_ISDIR(mode):
            raise FlightDataError(path, "is a folder, not a flight file")
        raise FlightDataError(path, f"is {file_kind(mode)}; give a regular flight file")
    with os.fdopen(fd, "rb") as f:
        os.set_blocking(fd, True)
        size = os.fstat(fd).st_size
        if size > max_bytes:
            raise FlightDataError(path, f"{size:,} bytes, over the limit of {max_bytes:,} "
                                        f"({cap})")
        intake = _Intake(path, max_bytes, cap)
        try:
            head = f.read(2)
            if head == b"\x1f\x8b":
                _gunzip(path, f, intake)
            else:
                intake.add(head)
                while chunk := f.read(READ_CHUNK):
                    intake.add(chunk)
        except OSError as exc:
            raise FlightDataError(path, f"cannot read ({exc.strerror or exc})") from None
    data = intake.bytes()
    if not data.strip():
        raise FlightDataError(path, "file is empty")
    if not intake.checked:  # a file shorter than the 64 KiB the intake checks as they come
        _check_text(path, data[:65536])
    return data


# A gzip file whose text is over BOMB_RATIO times its compressed size (past BOMB_MIN_BYTES) is
# refused as it expands: flight data compresses 4-6 times (the Schiphol hour: 4.1, generated
# traffic: 5.9); a file of one repeated line, 1,000 times.
BOMB_RATIO = 100
BOMB_MIN_BYTES = 64 << 20


class _Intake:
    """The bytes of a file as they arrive, with the caps checked on every piece: the byte cap,
    the row cap (lines counted as they come), the line-length cap and, for gzip, the ratio of
    text to compressed bytes. Memory then never holds more than the caps allow."""

    def __init__(self, path: Path, max_bytes: int, cap: str) -> None:
        self.path, self.max_bytes, self.cap = path, max_bytes, cap
        self.max_rows = file_cap("VIZ_APP_MAX_ROWS")
        self.max_line = file_cap("VIZ_APP_MAX_LINE_BYTES")
        self.pieces: list[bytes] = []
        self.size = 0
        self.rows = 0
        self.line_start = 0  # offset of the current line's first byte
        self.checked = False  # the first 64 KiB checked as text (a binary file stops there)

    def room(self) -> int:
        return self.max_bytes + 1 - self.size

    def add(self, piece: bytes, compressed: int = 0) -> None:
        if not piece:
            return
        path = self.path
        self.pieces.append(piece)
        self.size += len(piece)
        if self.size > self.max_bytes:
            raise FlightDataError(path, f"decompresses to more than {self.max_bytes:,} bytes, "
                                        f"the limit ({self.cap})" if compressed else
                                  f"more than {self.max_bytes:,} bytes, the limit ({self.cap})")
        if compressed and self.size > BOMB_MIN_BYTES and self.size > BOMB_RATIO * compressed:
            raise FlightDataError(path, f"decompresses to over {BOMB_RATIO} times its size "
                                        f"({self.size:,} bytes from {compressed:,} so far): a "
                                        f"compression bomb, not flight data")
        if not self.checked and self.size >= 65536:
            _check_text(path, b"".join(self.pieces)[:65536])
            self.checked = True
        lines = piece.count(b"\n")
        self.rows += lines
        if self.rows > self.max_rows:
            raise FlightDataError(path, f"more than {self.max_rows:,} lines, the row limit "
                                        f"(VIZ_APP_MAX_ROWS)")
        if lines:
            self.line_start = self.size - (len(piece) - piece.rfind(b"\n") - 1)
        if self.size - self.line_start > self.max_line:
            raise FlightDataError(path, f"line {self.rows + 1:,} is longer than "
                                        f"{self.max_line:,} bytes, the limit "
                                        f"(VIZ_APP_MAX_LINE_BYTES)")

    def bytes(self) -> bytes:
        data = b"".join(self.pieces)
        self.pieces = []
        return data


def _gunzip(path: Path, f: io.BufferedReader, intake: _Intake) -> None:
    """Decompress gzip member after member into ``intake``, which refuses as soon as a cap is
    passed."""
    inflate = zlib.decompressobj(16 + zlib.MAX_WBITS)
    pending = b"\x1f\x8b" + f.read(READ_CHUNK)
    taken = 0  # compressed bytes the decompressor has taken so far
    try:
        while pending:
            text = inflate.decompress(pending, min(intake.room(), GUNZIP_PIECE))
            # at a member's end zlib may leave the bytes after it in unused_data and in
            # unconsumed_tail alike: eof is asked first
            left = inflate.unused_data if inflate.eof else inflate.unconsumed_tail
            taken += len(pending) - len(left)
            intake.add(text, max(taken, 1))
            if inflate.eof:  # another member may follow
                pending = inflate.unused_data or f.read(READ_CHUNK)
                inflate = zlib.decompressobj(16 + zlib.MAX_WBITS)
                if not pending.strip(b"\x00"):
                    break
            elif inflate.unconsumed_tail:
                pending = inflate.unconsumed_tail
            else:
                pending = f.read(READ_CHUNK)
                if not pending:
                    raise FlightDataError(path, "broken gzip file (it ends early)")
    except zlib.error as exc:
        raise FlightDataError(path, f"broken gzip file ({exc})") from None


def _check_text(path: Path, head: bytes) -> None:
    if b"\x00" in head:
        raise FlightDataError(path, "binary file, expected CSV or JSON lines text")
    try:
        head.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        if exc.start < len(head) - 4:  # not only a character cut at the end of the sample
            raise FlightDataError(path, f"not UTF-8 text (byte {exc.start}); expected CSV or "
                                        f"JSON lines") from None


TEXT_COLUMNS = ("icao24", "callsign", "typecode")


def _header(path: Path, form: Layout) -> list[str]:
    names = next(csv.reader([form.header], delimiter=form.sep), [])
    max_columns = file_cap("VIZ_APP_MAX_COLUMNS")
    if len(names) > max_columns:
        raise FlightDataError(path, f"{len(names):,} columns, over the limit of {max_columns:,} "
                                    f"(VIZ_APP_MAX_COLUMNS)", row=1)
    return names


def read_csv(path: Path, data: bytes) -> tuple[pd.DataFrame, np.ndarray]:
    form = layout(data, 2)  # raw frames need two columns
    names = _header(path, form)
    # Text columns as categories (one string per distinct value, not per row); raw frames as
    # text; every other column as pandas infers it: numbers, or text where a cell is bad.
    # An address of six digits stays text: as a category pandas would read 004123 as 4123.
    dtype: dict[str, str] = {}
    for name in names:
        key = name.lower().strip()
        if key in FRAME_COLUMNS or key == "icao24":
            dtype[name] = "str"
        elif key in TEXT_COLUMNS:
            dtype[name] = "category"
    _check_first_row(path, form, names)
    skipped: list[int] = []
    try:
        try:
            chunks = _parse_csv(data, dtype, "error", form)
        except pd.errors.ParserError as exc:
            if not _TOO_MANY.search(str(exc)):
                raise
            # a row with more fields than the header: read again, each such row left out and
            # counted with the line pandas names (warnings are caught only for such a file)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", pd.errors.ParserWarning)
                chunks = _parse_csv(data, dtype, "warn", form)
            skipped = _skipped_lines(caught)
        raw = _concat_chunks(chunks) if chunks else pd.DataFrame(columns=names)
        del chunks
    except pd.errors.ParserError as exc:
        raise FlightDataError(path, f"CSV does not parse: {str(exc).strip().splitlines()[-1]}") \
            from None
    except pd.errors.EmptyDataError:
        raise FlightDataError(path, "file is empty") from None
    except UnicodeDecodeError as exc:
        raise FlightDataError(path, f"not UTF-8 text (byte {exc.start}); expected CSV or JSON "
                                    f"lines") from None
    if raw.empty and skipped:
        raise FlightDataError(path, f"every row has more fields than the header's "
                                    f"{len(names)}", row=skipped[0])
    if raw.empty:
        raise FlightDataError(path, "header but no data rows")
    if skipped:
        raw.attrs[WRONG_FIELDS] = (len(skipped), skipped[0])
    if all(_looks_like_number(c) or HEX_FIELD.fullmatch(c) for c in map(str, raw.columns)):
        # A header-less frame file such as pyModeS' samples: ts, icao, hex
        raw = pd.read_csv(io.BytesIO(data), dtype=str, header=None, encoding="utf-8-sig")
        if raw.shape[1] == 3:
            raw.columns = ["timestamp", "icao24", "frame"]
        elif raw.shape[1] == 2:
            raw.columns = ["timestamp", "frame"]
        else:
            raise FlightDataError(path, "no header row; expected column names such as "
                                        + ", ".join(REQUIRED))
        return raw, np.arange(1, len(raw) + 1)
    return raw, row_lines(data, len(raw), skipped)


WRONG_FIELDS = "with more fields than the header"  # DataFrame.attrs: (count, first line)
_TOO_MANY = re.compile(r"Expected \d+ fields in line \d+, saw \d+")
_SKIPPED = re.compile(r"Skipping line (\d+): expected \d+ fields")


def _parse_csv(data: bytes, dtype: dict[str, str], bad_lines: str, form: Layout
               ) -> list[pd.DataFrame]:
    """pandas' reading of the CSV, in pieces: its own buffers then grow with a piece, not with
    the file. ``index_col=False``: a trailing comma on every row is no index column."""
    return list(pd.read_csv(io.BytesIO(data), dtype=dtype or None, skip_blank_lines=True,
                            keep_default_na=False, na_values=[""], encoding="utf-8-sig",
                            low_memory=False, chunksize=CSV_CHUNK_ROWS, on_bad_lines=bad_lines,
                            index_col=False, sep=form.sep,
                            decimal=form.decimal))


def _check_first_row(path: Path, form: Layout, names: list[str]) -> None:
    """A first row with values past the header's names (which pandas would cut off)."""
    if form.first_row is None:
        return
    row, text = form.first_row
    fields = next(csv.reader([text], delimiter=form.sep), [])
    if any(f.strip() for f in fields[len(names):]):
        raise FlightDataError(path, f"the row has more fields than the header's {len(names)} "
                                    f"names: a column name is missing", row=row)


def _skipped_lines(caught: list[warnings.WarningMessage]) -> list[int]:
    """The lines pandas left out for too many fields; any other warning is passed on."""
    lines = []
    for w in caught:
        found = [int(n) for n in _SKIPPED.findall(str(w.message))]
        if found:
            lines += found
        else:
            warnings.warn(w.message, w.category, stacklevel=3)
    return sorted(lines)


_NOT_BRACKETS = bytes(sorted(set(range(256)) - set(b"[]{}")))


CSV_CHUNK_ROWS = 1_000_000


def _concat_chunks(chunks: list[pd.DataFrame]) -> pd.DataFrame:
    """One table from the parser's pieces; category columns keep one set of categories."""
    if len(chunks) == 1:
        return chunks[0]
    columns = list(chunks[0].columns)
    categorical = [c for c in columns
                   if all(isinstance(ch[c].dtype, pd.CategoricalDtype) for ch in chunks)]
    merged = {c: union_categoricals([ch[c] for ch in chunks]) for c in categorical}
    for ch in chunks:
        ch.drop(columns=categorical, inplace=True)
    raw = pd.concat(chunks, ignore_index=True)
    for c in categorical:
        raw[c] = pd.Categorical(merged[c])
    return raw[columns]


def _json_depth(data: bytes) -> int:
    """Deepest nesting of [ and { (an upper bound: brackets inside strings count too)."""
    brackets = np.frombuffer(data.translate(None, _NOT_BRACKETS), dtype=np.uint8)
    if not brackets.size:
        return 0
    step = np.where((brackets == ord("[")) | (brackets == ord("{")), 1, -1).astype(np.int32)
    return int(np.cumsum(step).max())


def read_json_lines(path: Path, data: bytes) -> tuple[pd.DataFrame, np.ndarray]:
    max_depth = file_cap("VIZ_APP_MAX_JSON_DEPTH")
    depth = _json_depth(data)
    if depth > max_depth:
        raise FlightDataError(path, f"JSON nested {depth} levels deep, over the limit of "
                                    f"{max_depth} (VIZ_APP_MAX_JSON_DEPTH); expected one flat "
                                    f"object per line")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FlightDataError(path, f"not UTF-8 text (byte {exc.start}); expected CSV or JSON "
                                    f"lines") from None
    try:
        raw = pd.read_json(io.StringIO(text), lines=True, dtype=False)
    except (ValueError, RecursionError) as exc:
        line = _first_bad_json_line(text)
        raise FlightDataError(path, f"JSON lines do not parse ({str(exc).splitlines()[0]})",
                              row=line) from None
    if raw.empty:
        raise FlightDataError(path, "no records")
    return raw, np.arange(1, len(raw) + 1)


def _first_bad_json_line(text: str) -> int | None:
    import json

    for i, line in enumerate(text.splitlines(), start=1):
        if line.strip():
            try:
                json.loads(line)
            except ValueError:
                return i
    return None


def _looks_like_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True
