"""Reading a small file the program needs (a preset, a truth table) without trusting ``stat()``.

A link to ``/dev/zero`` or a FIFO reports 0 bytes to ``stat()`` and is then read without end,
or blocks. :func:`read_regular` opens without blocking, refuses anything but a regular file,
and reads at most ``max_bytes + 1`` bytes, so a file that grows or lies is refused at the cap.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

CHUNK = 1 << 16


class NotReadable(ValueError):
    """The file is not a regular file, or is over its cap; ``str()`` says which, in words."""


def file_kind(mode: int) -> str:
    """What a file that is not a regular one is, in words ("a named pipe")."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_regular(path: Path, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes``.

    Raises OSError (missing, no permission) or :class:`NotReadable`.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise NotReadable(f"is {file_kind(mode)}, not a regular file")
        os.set_blocking(fd, True)
        chunks: list[bytes] = []
        total = 0
        while True:
            piece = os.read(fd, min(CHUNK, max_bytes + 1 - total))
            if not piece:
                return b"".join(chunks)
            chunks.append(piece)
            total += len(piece)
            if total > max_bytes:
                raise NotReadable(f"larger than {max_bytes:,} bytes")
    finally:
        os.close(fd)
