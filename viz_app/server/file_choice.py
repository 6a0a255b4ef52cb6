"""The "Flight" folder at the top of a tab: which file it shows and which own track the wind
filter measures distances from.

- *Flight file*: the server's files (the ``--flight`` file and the bundled samples) and the
  files this tab uploaded; picking one rebuilds the tab on it.
- *Upload a flight file*: read by the core with its limits (:mod:`viz_app.shared.flight_library`); a
  refused file leaves the tab on its file with the core's one-line error as a notification.
  The transfer itself is kept within the cap as it arrives (:mod:`viz_app.server.upload_limits`:
  a refused transfer never reaches the tab but for its refusal, :meth:`FileChoice.refuse`);
  the browser's own upload notice ends when the file has been read, never as "uploaded
  successfully" for a refused one, and a refused file's bytes are let go with its button.
- *Own track*: a ground station at the file's reference point, or any aircraft of the file. It
  sets d in R = R_alt + α·d (eq. 10 of the wind paper); changing it reruns the wind filter for
  this tab (the tab is rebuilt on the same file and keeps its time, wind settings and mass
  target and type).

The switch itself is the server's ``App.switch_file``: nothing here touches the tab's
session but through it, and other tabs are never disturbed. While a switch runs, the folder's
controls are disabled and the status says what is opening.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import viser

from core import file_cap
from viz_app.shared.flight_library import GROUND, UPLOAD_CAP, FlightLibrary, safe_file_name
from viz_app.tabs.mass.choice import aircraft_labels

if TYPE_CHECKING:
    from viz_app.server.upload_limits import UploadGate
    from viz_app.session.session import Session

log = logging.getLogger("viz_app")

Switch = Callable[..., "Session | None"]


def own_options(library: FlightLibrary, name: str, session: Session) -> dict[str, str]:
    """label → own-track key for the dropdown: the ground station, then every aircraft."""
    data = session.app
    try:
        default = library.source(name).own
    except ValueError:  # an upload forgotten meanwhile: the tab still shows its data
        default = None
    station = default.label if default is not None and default.kind == "ground" \
        else "ground station at the file's reference point"
    out = {f"{station}": GROUND}
    counts = data.flight.frame["icao24"].value_counts()
    for icao, label in aircraft_labels(data.flight).items():
        if counts.get(icao, 0) >= 2:
            out[f"aircraft {label}"] = icao
    return out


def carry_over(old: Session, new: Session) -> None:
    """Same file, another own track: keep the time, the wind settings and the mass choice."""
    with old.lock:
        time_s, wind = old.playback.time_s, old.wind.settings
        target, aircraft = old.mass.runner.target, old.mass.runner.aircraft
    if (target, aircraft) != (new.mass.runner.target, new.mass.runner.aircraft):
        with new.guard.writing():
            new.mass.choice.show(target, aircraft)
        new.mass.choose(target, aircraft)
    if wind != new.wind.settings:
        new.apply_wind_settings(wind)
    new.playback.seek(time_s)


class FileChoice:
    """The folder's controls in one tab; ``switch`` is ``App.switch_file``."""

    def __init__(self, client: viser.ClientHandle, library: FlightLibrary, name: str,
                 own: str | None, session: Session, switch: Switch,
                 uploads: UploadGate | None = None) -> None:
        self.client, self.library, self.name, self._switch = client, library, name, switch
        self._uploads = uploads  # the server's transfers: told when a file was read
        self.session = session
        self._busy = threading.Lock()
        self._writing = False  # the program puts a dropdown back: its callback does nothing
        self.last_notice = ""  # the last error shown (tests)
        self._accepted = False  # the upload being read was taken
        self.closed = False  # the tab was rebuilt: these handles are gone
        gui = client.gui
        self.own_by_label = own_options(library, name, session)
        own_key = library.own_key(name, own)
        own_label = next((k for k, v in self.own_by_label.items() if v == own_key),
                         next(iter(self.own_by_label)))
        # closed: the tabs start high in the panel; its title names the file
        self._folder = gui.add_folder(f"Flight: {name}", order=0.0, expand_by_default=False)
        with self._folder:
            self.file = gui.add_dropdown(
                "Flight file", library.names(client.client_id), initial_value=name,
                hint="the bundled samples, the file the server was started with, and the files "
                     "this tab uploaded; picking one rebuilds this tab on it")
            self.upload = self._upload_button()
            self.own = gui.add_dropdown(
                "Own track", tuple(self.own_by_label), initial_value=own_label,
                hint="where the wind filter measures the distance d of each report from: "
                     "R = R_alt + α·d (eq. 10); changing it reruns the wind filter")
            self.status = gui.add_markdown(self._summary())
        self.own_key = self.own_by_label[own_label]
        self.file.on_update(self._guarded(self._on_file))
        self.own.on_update(self._guarded(self._on_own))

    def _upload_button(self, order: float | None = None) -> viser.GuiUploadButtonHandle:
        """The upload button (call inside the folder)."""
        mb = file_cap(UPLOAD_CAP) / 2**20
        button = self.client.gui.add_upload_button(
            "Upload a flight file", icon=viser.Icon.UPLOAD, order=order,
            hint=f"CSV, OpenSky, raw Mode-S frames or JSON lines, gzipped or not, up to "
                 f"{mb:,.0f} MB; only this tab sees it")
        button.on_upload(lambda _event: self.receive(button.value))
        if self._uploads is not None:
            self._uploads.expect_verdict(self.client.client_id, self.client.gui, button)
        return button

    def _summary(self) -> str:
        d = self.session.app
        return (f"*{len(d.flight.aircraft):,} aircraft over {d.duration_s / 60:.0f} min; "
                f"own track: {d.own.label}*")

    # --- actions ------------------------------------------------------------------------------

    def _guarded(self, action: Callable[[Any], None]) -> Callable[[Any], None]:
        """One switch at a time in this tab; an error is shown, never raised into viser."""
        def run(event: Any) -> None:
            if self._writing or self.closed:
                return
            if not self._busy.acquire(blocking=False):
                self._put_back()
                self._notify("Busy", "this tab is opening a file: try again when it is done")
                return
            try:
                action(event)
            except Exception as exc:
                log.exception("flight choice failed")
                self._notify("Not done", str(exc).splitlines()[0] if str(exc) else repr(exc))
                if not self.closed:
                    self._put_back()
            finally:
                self._busy.release()
        return run

    def _on_file(self, _event: Any) -> None:
        name = str(self.file.value)
        if name == self.name:
            return
        if name not in self.library.names(self.client.client_id):
            self._put_back()
            raise ValueError(f"{name!r} is not among this tab's files")
        self._open(name, None, None)

    def _on_own(self, _event: Any) -> None:
        label = str(self.own.value)
        key = self.own_by_label.get(label)
        if key is None:
            self._put_back()
            raise ValueError(f"{label!r} is not among the own tracks")
        if key == self.own_key:
            return
        self._open(self.name, key, carry_over)

    def receive(self, up: viser.UploadedFile) -> None:
        """An uploaded file arrived (viser's thread pool; tests call it with a file)."""
        self._accepted = False
        try:
            self._guarded(lambda _event: self._read_upload(up))(None)
        finally:
            self._settle()

    def refuse(self, filename: str, reason: str) -> None:
        """The server refused the transfer of ``filename`` before it was whole (too large,
        too slow, ...): the refusal alone, the tab untouched."""
        self._notify("Upload refused", f"{safe_file_name(filename)}: {reason}", seconds=15.0)

    def _settle(self) -> None:
        """Tell the server's transfers whether the file was taken (once per file). viser keeps
        the last file in its button: after a refused one the button is replaced, so that the
        refused bytes go."""
        if self._uploads is None or not self._uploads.settle(
                self.client.client_id, self.client.gui, self.upload, self._accepted):
            return
        if not self._accepted and not self.closed:
            old = self.upload
            with self._folder:
                self.upload = self._upload_button(order=old.order)
            old.remove()

    def _read_upload(self, up: viser.UploadedFile) -> None:
        self._disable(f"Reading the upload **{safe_file_name(up.name)}**…")  # no raw name: markdown
        note = self.client.add_notification("Reading the upload", "…", loading=True,
                                            with_close_button=False)
        try:
            name = self.library.add_upload(up.name, up.content, self.client.client_id,
                                           progress=lambda text: setattr(note, "body", text))
        except ValueError as exc:  # FlightDataError: the core's one line
            note.remove()
            self._disable(None)
            self._notify("Upload refused", str(exc), seconds=15.0)
            return
        note.remove()
        self._accepted = True
        self._settle()  # the browser's upload notice ends before the tab is rebuilt on it
        self._open(name, None, None)

    def _open(self, name: str, own: str | None, carry: Callable[..., None] | None) -> None:
        self._disable(f"Opening **{name}**…")
        self._switch(self.client, name, own, carry)
        if not self.closed:  # not opened: the tab stays on its file, as it was
            self._disable(None)
            self._put_back()

    def close(self) -> None:
        """The tab is being rebuilt: this folder's handles go with its GUI."""
        self.closed = True

    # --- views --------------------------------------------------------------------------------

    def _disable(self, reason: str | None) -> None:
        """Controls off while ``reason`` holds (shown), on again with ``None``."""
        for h in (self.file, self.upload, self.own):
            h.disabled = reason is not None
        self.status.content = reason if reason is not None else self._summary()

    def _put_back(self) -> None:
        """The dropdowns back to what the tab shows."""
        self._writing = True
        try:
            for h, value in ((self.file, self.name), (self.own, next(
                    (k for k, v in self.own_by_label.items() if v == self.own_key), None))):
                if value is not None and h.value != value:
                    h.value = value
        finally:
            self._writing = False

    def _notify(self, title: str, body: str, seconds: float = 8.0) -> None:
        self.last_notice = f"{title}: {body}"
        try:
            self.client.add_notification(title, body, color="red", auto_close_seconds=seconds)
        except Exception:
            log.debug("notification not sent", exc_info=True)
