"""The flight files a server offers, and the :class:`AppData` of each (file, own track).

:class:`FlightLibrary` is the server's one place to get an :class:`AppData`. It knows the
files by name (the ``--flight`` file, the bundled samples, the files a tab uploaded) and loads
an entry only when a tab asks for it (:meth:`FlightLibrary.get`), under a per-entry lock
(:class:`viz_app.shared.once_per_key.OncePerKey`): tabs
that ask for the same (file, own track) at once wait for one load and share the same object,
so its :class:`viz_app.shared.run_cache.RunCache` is shared too. Another own track of a file already
held is derived from it (the flight, traffic, runways and target are reused; the distances d
of eq. 10 and the run cache are new). At most ``max_files`` files and ``max_entries`` entries
are held; the least recently used goes first (a tab that shows it keeps its own reference).
The run cache of an entry loaded here holds ``ENTRY_MASS_BYTES`` of particle-filter runs.

Uploads (:meth:`FlightLibrary.add_upload`) go through the core's reader and its limits: the
size is checked before anything is written (``VIZ_APP_MAX_UPLOAD_BYTES``, which also caps the
gunzipped bytes), the name is reduced to a plain file name, the bytes are written only inside
the library's temporary folder, one upload is read at a time, and a refused file raises the
core's one-line :class:`core.FlightDataError` naming the file as the user called it. An upload
is listed only for the tab (``owner``) that sent it, at most ``MAX_UPLOADS_PER_OWNER`` each,
and numbered among the uploads read ("(upload 2)"): a refused one takes no number. Before any
of this, the server keeps the transfer itself within the cap as its parts arrive
(:mod:`viz_app.server.upload_limits`).

``own`` keys: ``None`` is the file's own default (the ``--own``/``--ground`` choice for the
``--flight`` file, a ground station at the file's reference point for the others);
``GROUND`` that station; an icao24 the track of that aircraft (airborne mode).
"""

from __future__ import annotations

import dataclasses
import os
import re
import shutil
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from pathlib import Path

from core import Flight, FlightDataError, ParameterError, file_cap, load_flight
from core.wind import OwnTrack, airborne, ground_station
from viz_app.shared.app_data import TAB_PARTICLES, AppData
from viz_app.shared.once_per_key import OncePerKey
from viz_app.shared.run_cache import MASS_BYTES, RunCache

SAMPLES = Path(__file__).resolve().parents[2] / "sample_flights"
GROUND = "ground"
MAX_FILES = 3  # distinct files held in memory
MAX_ENTRIES = 4  # (file, own track) entries held
# the shared particle-filter runs of an entry the library loads (the --flight file's own entry
# keeps the full MASS_BYTES): at most MASS_BYTES + 3 × MASS_BYTES / 3 over all entries held
ENTRY_MASS_BYTES = MASS_BYTES // MAX_FILES
MAX_UPLOADS_PER_OWNER = 2
UPLOAD_CAP = "VIZ_APP_MAX_UPLOAD_BYTES"
# an upload that gets no part for this long is dropped (viz_app.server.upload_limits); the
# browser sends 512 KiB parts: 30 s leaves room for a connection down to about 20 kB/s
UPLOAD_IDLE = "VIZ_APP_UPLOAD_IDLE_S"
UPLOAD_IDLE_S = 30.0
FLIGHT_SUFFIXES = (".csv", ".csv.gz", ".json", ".jsonl", ".jsonl.gz", ".txt", ".gz")

Progress = Callable[[str], None]


@dataclass(frozen=True)
class FlightSource:
    """A file the library can load: its name in the app and how to open it."""

    name: str
    path: Path
    target: str | None = None  # the mass target (None: the longest usable climb)
    aircraft: str | None = None  # the type override of the mass filter
    own: OwnTrack | None = None  # the default own track (None: ground station at the origin)
    owner: Hashable | None = None  # the tab that uploaded it (None: every tab sees it)


def bundled_samples(folder: Path = SAMPLES) -> list[Path]:
    """The flight files of ``sample_flights/`` (the wind truth tables left out), sorted."""
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.is_file() and p.name.endswith(
        (".csv", ".csv.gz", ".jsonl")) and "_wind_truth" not in p.name)


def upload_idle_s() -> float:
    """Seconds an upload may go without a part: ``VIZ_APP_UPLOAD_IDLE_S``, else 30."""
    text = os.environ.get(UPLOAD_IDLE)
    if text is None:
        return UPLOAD_IDLE_S
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"{UPLOAD_IDLE}={text!r}: expected a number of seconds") from None
    if not 0 < value < float("inf"):
        raise ParameterError(f"{UPLOAD_IDLE}={text!r}: must be positive")
    return value


def safe_file_name(name: str) -> str:
    """A plain file name from whatever a browser sent: no folders, no odd characters."""
    base = re.split(r"[\\/]", str(name))[-1]
    base = re.sub(r"[^A-Za-z0-9._-]+", "_", base).lstrip("._-")[:80]
    if not base.lower().endswith(FLIGHT_SUFFIXES):
        base += ".csv"
    return base if len(base) > 4 else "upload.csv"


class FlightLibrary:
    """The server's flight files and their loaded :class:`AppData` (thread-safe)."""

    def __init__(self, particles: int = TAB_PARTICLES, max_files: int = MAX_FILES,
                 max_entries: int = MAX_ENTRIES) -> None:
        self.particles, self.max_files, self.max_entries = particles, max_files, max_entries
        self._sources: dict[str, FlightSource] = {}
        self._held: OrderedDict[tuple[str, str], AppData] = OrderedDict()
        self._lock = threading.Lock()
        self._once: OncePerKey[AppData] = OncePerKey(self._lock)
        self._upload_lock = threading.Lock()
        self._pinned: set[str] = set()  # files never dropped (what a new tab opens)
        self._upload_dir: Path | None = None
        self._uploads = 0
        self.loads = 0  # files read (tests)

    # --- what is offered ----------------------------------------------------------------------

    def add(self, path: Path, *, name: str | None = None, target: str | None = None,
            aircraft: str | None = None, own: OwnTrack | None = None,
            data: AppData | None = None) -> str:
        """Offer ``path`` (``data``: its entry, already loaded); returns its name (the one it
        already has when it is offered already: its options stay those given first)."""
        path = Path(path)
        name = name or path.name
        with self._lock:
            same = next((s.name for s in self._sources.values() if s.owner is None
                         and s.path.resolve() == path.resolve()), None)
            if same is not None:
                if data is not None and (same, self.own_key(same, None)) not in self._held:
                    self._hold((same, self.own_key(same, None)), data)
                return same
            if name in self._sources:
                name = f"{name} ({path.parent.name})"
            self._sources[name] = FlightSource(name, path, target, aircraft, own)
            if data is not None:
                self._hold((name, self.own_key(name, None)), data)
        return name

    def add_samples(self, folder: Path = SAMPLES) -> list[str]:
        """Offer every bundled sample not offered yet."""
        with self._lock:
            known = {s.path.resolve() for s in self._sources.values()}
        return [self.add(p) for p in bundled_samples(folder) if p.resolve() not in known]

    def names(self, owner: Hashable | None = None) -> list[str]:
        """Names a tab may pick: the shared files, then its own uploads."""
        with self._lock:
            srcs = list(self._sources.values())
        return ([s.name for s in srcs if s.owner is None]
                + [s.name for s in srcs if s.owner is not None and s.owner == owner])

    def source(self, name: str) -> FlightSource:
        with self._lock:
            src = self._sources.get(name)
        if src is None:
            raise FlightDataError(name, "not among the files of this server (an upload is "
                                        "kept only while its tab is open)")
        return src

    def own_key(self, name: str, own: str | None) -> str:
        """The key of an own-track choice (``None`` → the file's default)."""
        if own is not None:
            return own.lower()
        src = self._sources.get(name)
        default = src.own if src is not None else None
        if default is not None and default.icao24 is not None:
            return default.icao24.lower()
        return GROUND

    # --- loading ------------------------------------------------------------------------------

    def held(self, name: str, own: str | None = None) -> AppData | None:
        """The entry if it is in memory now (no load)."""
        with self._lock:
            return self._held.get((name, self.own_key(name, own)))

    def get(self, name: str, own: str | None = None, progress: Progress | None = None
            ) -> AppData:
        """The :class:`AppData` of ``name`` with own track ``own``, loaded if not held.

        Raises :class:`core.FlightDataError` (bad or vanished file) or
        :class:`core.ParameterError` (an own track the file does not have)."""
        src = self.source(name)
        with self._lock:
            key = (name, self.own_key(name, own))

        def lookup() -> AppData | None:
            hit = self._held.get(key)
            if hit is not None:
                self._held.move_to_end(key)
            return hit

        def compute() -> AppData:
            with self._lock:
                base = next((d for (n, _), d in self._held.items() if n == name), None)
            return self._build(src, key[1], base, progress)

        return self._once.get(key, lookup, compute, lambda data: self._hold(key, data))

    def _build(self, src: FlightSource, own_key: str, base: AppData | None,
               progress: Progress | None) -> AppData:
        say = progress or (lambda _text: None)
        if base is None:
            say(f"reading {src.name}…")
            flight = load_flight(src.path, progress=lambda d, t: say(
                f"decoding Mode-S frames of {src.name}: {100 * d // max(t, 1)} %"),
                byte_cap=UPLOAD_CAP if src.owner is not None else "VIZ_APP_MAX_BYTES")
            self.loads += 1
            say(f"{src.name}: wind reports, runways and the mass target…")
            own = self._own(src, flight, own_key)
            data = AppData.load(flight, own, target=src.target, aircraft=src.aircraft,
                                particles=self.particles)
            return dataclasses.replace(data, cache=RunCache(mass_bytes=ENTRY_MASS_BYTES))
        say(f"{src.name}: distances to the own track…")
        own = self._own(src, base.flight, own_key)
        return dataclasses.replace(base, own=own, d_nm=own.distance_nm(
            base.observations.east_m, base.observations.north_m),
            cache=RunCache(mass_bytes=ENTRY_MASS_BYTES))

    @staticmethod
    def _own(src: FlightSource, flight: Flight, own_key: str) -> OwnTrack:
        if src.own is not None and (src.own.icao24 or GROUND) == own_key:
            return src.own
        return ground_station(flight) if own_key == GROUND else airborne(flight, own_key)

    def pin(self, name: str) -> None:
        """Never drop the default entry of ``name`` (the file a new tab opens)."""
        with self._lock:
            self._pinned.add(name)

    def _hold(self, key: tuple[str, str], data: AppData) -> None:
        """Keep ``data`` (under ``self._lock``), dropping the least recently used beyond the
        bounds (never ``key`` itself nor a pinned file's default entry)."""
        self._held[key] = data
        self._held.move_to_end(key)
        while len(self._held) > self.max_entries \
                or len({n for n, _ in self._held}) > self.max_files:
            old = next((k for k in self._held if k != key and not (
                k[0] in self._pinned and k[1] == self.own_key(k[0], None))), None)
            if old is None:
                return
            del self._held[old]

    # --- uploads ------------------------------------------------------------------------------

    def add_upload(self, filename: str, content: bytes, owner: Hashable,
                   progress: Progress | None = None) -> str:
        """Read an uploaded file; its name in the library (listed for ``owner`` only).

        Raises :class:`core.FlightDataError` with a one-line message naming the file as sent."""
        shown = safe_file_name(filename)
        cap = file_cap(UPLOAD_CAP)
        if len(content) > cap:
            raise FlightDataError(shown, f"{len(content):,} bytes, over the upload limit of "
                                         f"{cap:,} ({UPLOAD_CAP})")
        if not self._upload_lock.acquire(blocking=False):
            raise FlightDataError(shown, "another upload is being read; try again in a moment")
        try:
            folder = Path(tempfile.mkdtemp(prefix="upload-", dir=self._folder()))
            path = folder / shown
            path.write_bytes(content)
            with self._lock:  # numbered when read: a refused file leaves the count as it was
                number = self._uploads + 1  # (one upload is read at a time)
                name = f"{shown} (upload {number})"
                self._sources[name] = FlightSource(name, path, owner=owner)
            try:
                self.get(name, progress=progress)
            except Exception as exc:
                self._drop(name)
                raise FlightDataError(shown, _without_folder(str(exc), path)) from None
            with self._lock:
                self._uploads = number
            self._trim_uploads(owner)
            return name
        finally:
            self._upload_lock.release()

    def _folder(self) -> Path:
        with self._lock:
            if self._upload_dir is None:
                self._upload_dir = Path(tempfile.mkdtemp(prefix="viz-app-uploads-"))
            return self._upload_dir

    def _trim_uploads(self, owner: Hashable) -> None:
        with self._lock:
            mine = [s.name for s in self._sources.values() if s.owner == owner]
        for name in mine[:-MAX_UPLOADS_PER_OWNER]:
            self._drop(name)

    def _drop(self, name: str) -> None:
        """Forget a file: its entries, and for an upload its bytes on disk."""
        with self._lock:
            src = self._sources.pop(name, None)
            for key in [k for k in self._held if k[0] == name]:
                del self._held[key]
        if src is not None and src.owner is not None:
            shutil.rmtree(src.path.parent, ignore_errors=True)

    def forget_owner(self, owner: Hashable) -> None:
        """A tab closed: its uploads go (a tab still showing one keeps its own data)."""
        with self._lock:
            mine = [s.name for s in self._sources.values() if s.owner == owner]
        for name in mine:
            self._drop(name)

    def close(self) -> None:
        """Remove the uploads' folder."""
        with self._lock:
            folder, self._upload_dir = self._upload_dir, None
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)


def _without_folder(message: str, path: Path) -> str:
    """The core's message about ``path`` without the temporary folder (and the name, which the
    caller puts first)."""
    text = message.replace(f"{path}: ", "", 1) if message.startswith(f"{path}: ") else message
    return text.replace(str(path.parent) + "/", "")
