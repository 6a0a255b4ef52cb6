"""Independent Monte-Carlo rounds on Dask, each written as it completes, resumable.

A round is a :class:`Round`: an experiment, a model (or case) name, an index and the keyword
arguments of a module-level function that computes it. Its seed comes from (experiment, model,
index) alone (:func:`round_seed`), so the numbers do not depend on the number of workers or the
order in which rounds finish. Each finished round is written to
``OUT/rounds/<experiment>/<model>/<index>.json`` (temporary file, then an atomic rename); a run
started again with the same ``OUT`` skips the rounds whose file is there.

The cluster: an in-process ``LocalCluster`` of worker processes (one thread each, BLAS limited to
one thread) by default, or an existing scheduler (``tcp://HOST:PORT``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import hashlib
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from core import ParameterError

CONNECT_TIMEOUT_S = 5.0
SCHEMES = ("tcp://", "tls://", "inproc://", "ws://", "wss://")


def round_seed(experiment: str, model: str, index: int) -> int:
    """A 63-bit seed from the round's identity only (stable across runs and platforms)."""
    digest = hashlib.sha256(f"{experiment}/{model}/{index}".encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1


@dataclass(frozen=True)
class Round:
    """One independent unit of work: ``fn(seed=round_seed(...), **kwargs)`` -> JSON-able dict."""

    experiment: str
    model: str
    index: int
    fn: Callable[..., dict[str, Any]]
    kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def seed(self) -> int:
        return round_seed(self.experiment, self.model, self.index)

    def path(self, out: Path) -> Path:
        return out / "rounds" / self.experiment / self.model / f"{self.index:05d}.json"


MMAP_THRESHOLD = 64 << 20  # bytes: 1M-particle arrays (4–8 MB) come from the heap
TRIM_THRESHOLD = 256 << 20  # bytes of freed memory a worker keeps
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters


@functools.cache  # once per process (find_library may start a subprocess)
def keep_freed_memory() -> bool:
    """In a worker started by Dask's nanny with ``MALLOC_TRIM_THRESHOLD_`` (any ``dask worker``),
    make glibc keep the particle arrays' memory between steps (``mallopt``): with Dask's
    value it goes back to the system after every step, and a 1M-particle round took 27 s
    instead of 18. True when applied; nothing elsewhere (local workers start without the
    variable, :func:`worker_environ`; other C libraries)."""
    if not os.environ.get("MALLOC_TRIM_THRESHOLD_"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return bool(libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)
                    and libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
    except (OSError, AttributeError):  # not glibc
        return False


def run_round(r: Round) -> dict[str, Any]:
    """Compute one round (on a worker)."""
    keep_freed_memory()
    t = time.perf_counter()
    result = r.fn(seed=r.seed, **r.kwargs)
    return {"experiment": r.experiment, "model": r.model, "index": r.index, "seed": r.seed,
            "result": result, "wall_s": time.perf_counter() - t}


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a unique temporary file in its folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_round(path: Path) -> dict[str, Any] | None:
    """A round file written earlier, or None when it is missing or unreadable (then rerun)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "result" in data else None


class RoundsProgress:
    """``rounds 12/40 · 0.8/s · 35 s left`` on stderr, redrawn in place on a terminal."""

    def __init__(self, total: int, label: str, stream: TextIO | None = None) -> None:
        self.total, self.label = total, label
        self.stream = stream if stream is not None else sys.stderr
        self.live = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self._last = 0.0

    def line(self, done: int, skipped: int) -> str:
        elapsed = time.perf_counter() - self.start
        computed = done - skipped
        rate = computed / elapsed if elapsed > 0 else 0.0
        left = (self.total - done) / rate if rate > 0 else math.inf
        eta = "?" if not math.isfinite(left) else f"{left:.0f} s left"
        return (f"{self.label}: rounds {done}/{self.total} ({skipped} from an earlier run) · "
                f"{rate:.2f}/s · {eta}")

    def update(self, done: int, skipped: int, final: bool = False) -> None:
        now = time.perf_counter()
        if not final and now - self._last < 0.5:
            return
        self._last = now
        if self.live:
            self.stream.write("\r" + self.line(done, skipped).ljust(79))
            if final:
                self.stream.write("\n")
        elif final or now - self.start > 1.0:
            self.stream.write(self.line(done, skipped) + "\n")
        self.stream.flush()


def check_scheduler(address: str) -> str:
    """The address, or ParameterError when it cannot be a Dask scheduler address."""
    if not address.startswith(SCHEMES) or address.split("://", 1)[1] in ("", ":"):
        raise ParameterError(f"--scheduler {address}: expected tcp://HOST:PORT")
    return address


def worker_environ() -> dict[str, Any]:
    """The environment a local worker process starts with: Dask's, less its
    ``MALLOC_TRIM_THRESHOLD_`` (glibc then hands the particle arrays' memory back to the system
    after every step and faults it in again: a 1M-particle round took 27 s instead of 16), and
    with ``MALLOC_ARENA_MAX=1`` (rounds run in a worker thread, whose own malloc arena is
    slower for these arrays than the main one). Measured in docs/reproduce.md."""
    import dask
    import distributed  # noqa: F401  (loads Dask's distributed configuration)

    env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    env.pop("MALLOC_TRIM_THRESHOLD_", None)
    env["MALLOC_ARENA_MAX"] = 1
    return env


MISSING_DASK = ("viz-app reproduce runs its rounds on Dask, which is not installed: "
                "pip install 'viz-app[reproduce]'")


def require_dask() -> None:
    """Refuse with one line naming the extra when Dask's distributed scheduler is missing."""
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        raise ParameterError(MISSING_DASK) from None


@contextmanager
def dask_client(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A distributed Client: the given scheduler, else a LocalCluster of worker processes."""
    require_dask()
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        address = check_scheduler(scheduler)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ParameterError(f"--scheduler {address}: cannot connect "
                                 f"({type(exc).__name__}: {str(exc).splitlines()[0][:120]})"
                                 ) from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or os.cpu_count() or 1
    if n < 1:
        raise ParameterError(f"--workers {workers}: must be at least 1")
    # Worker processes inherit the environment: one BLAS thread each (small matrices, see
    # docs/reproduce.md).
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import dask

    with dask.config.set({"distributed.nanny.pre-spawn-environ": worker_environ()}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=50)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def computation_order(rounds: Sequence[Round]) -> list[Round]:
    """Round-major: round 0 of every experiment and model, then round 1, ... so that an
    interrupted run leaves every model with about as many rounds as the others. Results do not
    depend on the order (each seed comes from the round's key)."""
    return sorted(rounds, key=lambda r: r.index)


def finished_rounds(rounds: Sequence[Round], out: Path
                    ) -> dict[tuple[str, str, int], dict[str, Any]]:
    """The records of ``rounds`` that an earlier run wrote to ``out``, by (experiment, model,
    index); a file whose seed is not the round's is not one of them (it is computed again)."""
    done: dict[tuple[str, str, int], dict[str, Any]] = {}
    for r in rounds:
        rec = load_round(r.path(out))
        if rec is not None and rec.get("seed") == r.seed:
            done[(r.experiment, r.model, r.index)] = rec
    return done


def run_rounds(rounds: Sequence[Round], out: Path, client: Any,
               label: str = "reproduce") -> tuple[list[dict[str, Any]], int]:
    """Every round's record (ordered as ``rounds``) and how many were computed now; rounds
    with a file in ``out`` from an earlier run are read, not computed again."""
    from dask.distributed import as_completed

    for stale in (out / "rounds").glob("**/.*.tmp"):  # left by a run killed mid-write
        stale.unlink(missing_ok=True)
    done = finished_rounds(rounds, out)
    todo = [r for r in rounds if (r.experiment, r.model, r.index) not in done]
    skipped = len(done)
    bar = RoundsProgress(len(rounds), label)
    bar.update(skipped, skipped)
    if todo:
        todo = computation_order(todo)
        by_key = {(r.experiment, r.model, r.index): r for r in todo}
        futures = client.map(run_round, todo, pure=False)
        for fut in as_completed(futures):
            rec = fut.result()
            key = (rec["experiment"], rec["model"], rec["index"])
            write_atomic(by_key[key].path(out), json.dumps(rec, allow_nan=False) + "\n")
            done[key] = rec
            bar.update(len(done), skipped)
    bar.update(len(done), skipped, final=True)
    return [done[(r.experiment, r.model, r.index)] for r in rounds], len(todo)
