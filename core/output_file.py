"""Writing an output file so that nothing the user had is lost and nothing half-written stays.

:func:`open_output` writes into a temporary file of a unique name in the target's folder,
created exclusively (``O_CREAT | O_EXCL``: it never opens an existing file, so never writes
through a planted symbolic link), and renames it over the target only when the writing has
succeeded (``os.replace``, atomic within a folder). On any other way out (an error, Ctrl-C,
SIGTERM) the temporary file is removed and the target is left as it was. Two runs writing the
same target each have their own temporary file; the later rename wins, neither fails. A target
that is itself a symbolic link is replaced by the file, not followed. Only SIGKILL (or a
crash of the machine) can leave a temporary file behind: ``.NAME.<random>.part``.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import stat
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from core.errors import ParameterError

PART_SUFFIX = ".part"


def _temporary_name(target: Path) -> Path:
    return target.with_name(f".{target.name}.{secrets.token_hex(6)}{PART_SUFFIX}")


def _create_exclusive(target: Path) -> tuple[int, Path]:
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) \
        | getattr(os, "O_CLOEXEC", 0)
    for _ in range(100):
        tmp = _temporary_name(target)
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {target}")


@contextlib.contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt while the block runs (main thread only), so that the
    clean-up below runs as on Ctrl-C."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.getsignal(signal.SIGTERM)
    replace = previous in (signal.SIG_DFL, None)
    if replace:
        signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        if replace:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def open_output(target: str | Path, option: str = "output", *, text: bool = True,
                newline: str | None = None) -> Iterator[IO[Any]]:
    """A file object that becomes ``target`` when the block ends without error.

    ``option`` names the option in the one-line error (``--json out.json: cannot write ...``).
    """
    target = Path(target)
    where = f"{option} {target}"
    if target.is_dir():
        raise ParameterError(f"{where}: is a folder")
    with _terminate_as_interrupt():
        try:
            fd, tmp = _create_exclusive(target)
        except OSError as exc:
            raise ParameterError(f"{where}: cannot write ({exc.strerror or exc})") from None
        renamed = False
        try:
            with contextlib.suppress(OSError):  # keep the permissions of the file replaced
                st = os.stat(target)
                if stat.S_ISREG(st.st_mode):
                    os.fchmod(fd, stat.S_IMODE(st.st_mode))
            mode = "w" if text else "wb"
            kwargs: dict[str, Any] = {"encoding": "utf-8", "newline": newline} if text else {}
            try:
                with os.fdopen(fd, mode, **kwargs) as f:
                    yield f
                    f.flush()
                    os.fsync(f.fileno())
                os.replace(tmp, target)
            except OSError as exc:
                raise ParameterError(f"{where}: cannot write ({exc.strerror or exc})") from None
            renamed = True
        finally:
            if not renamed:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)


def check_output(target: str | Path, option: str = "output") -> None:
    """The checks :func:`open_output` would fail on, made before any work: ``target`` is a
    folder, or its folder is missing or not writable."""
    target = Path(target)
    where = f"{option} {target}"
    folder = target.parent  # "." for a bare name
    if target.is_dir():
        raise ParameterError(f"{where}: is a folder")
    if not folder.is_dir():
        raise ParameterError(f"{where}: no folder {folder}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ParameterError(f"{where}: cannot write in {folder}")


def write_output(target: str | Path, data: str | bytes, option: str = "output") -> None:
    """Write ``data`` to ``target`` through :func:`open_output`."""
    with open_output(target, option, text=isinstance(data, str)) as f:
        f.write(data)
