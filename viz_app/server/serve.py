"""``viz-app --flight PATH``: load the file, start viser, one :class:`Session` per browser tab.

The file is loaded (and the wind observations quality-controlled, the runways estimated, the
mass target picked) before any server starts, so a bad file ends with the core's one-line
:class:`core.errors.FlightDataError` and no server. viser silently takes the next free port
when the asked one is busy: the address printed is the real one (``server.get_port()``).
"""

from __future__ import annotations

import argparse
import logging
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import viser

from core import LIMITS, ParameterError, ProgressBar, check_particles, load_flight
from viz_app.scene.terminal import aim_camera
from viz_app.server.checked_gui import check_inputs
from viz_app.server.classroom import Classroom
from viz_app.server.compile_toast import CompileToast
from viz_app.server.file_choice import FileChoice
from viz_app.server.links import (
    LEAD,
    Handshakes,
    Routes,
    lead_cookie,
    page_origin,
    same_token,
    serving_links,
    view_query,
)
from viz_app.server.memory import limit_arenas, release_freed_memory
from viz_app.server.origin import (
    OriginPolicy,
    checking_origin,
    is_loopback,
    normalise_origin,
    primary_address,
)
from viz_app.server.presets import Preset, load_presets
from viz_app.server.upload_limits import UploadGate
from viz_app.server.view_state import ViewState, decode
from viz_app.server.view_tools import FileLink, ViewTools
from viz_app.session.session import AppData, Session
from viz_app.shared.app_data import TAB_PARTICLES
from viz_app.shared.flight_library import FlightLibrary
from viz_app.shared.own_track_args import own_track_from_args

log = logging.getLogger("viz_app")

PANEL_PX = 480  # width of the docked control panel


def _origin(text: str) -> str:
    try:
        return normalise_origin(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _check_host(host: str) -> None:
    try:
        socket.getaddrinfo(host, None)
    except (socket.gaierror, UnicodeError):
        raise ParameterError(f"--host {host}: not an address of this machine or a name that "
                             f"resolves") from None


def add_serve_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--flight", required=True, type=Path,
                        help="flight file (project CSV, OpenSky, raw Mode-S frames, JSON lines)")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to listen on (default %(default)s: this machine only)")
    parser.add_argument("--allow-origin", type=_origin, action="append", default=[],
                        metavar="URL", help="also accept the websocket of pages from this "
                        "origin, e.g. http://proxy.example:80 (repeatable; default: only pages "
                        "this server served)")
    parser.add_argument("--port", type=LIMITS["port"], default=8080,
                        help="port (default %(default)s)")
    parser.add_argument("--particles", type=LIMITS["particles"], default=TAB_PARTICLES, metavar="N",
                        help="particles a new tab's mass filter starts with (default %(default)s)")
    parser.add_argument("--aircraft", metavar="TYPE",
                        help="aircraft type for the mass filter (default: the file's typecode)")
    parser.add_argument("--target", metavar="ICAO24",
                        help="aircraft of the mass estimate (default: the longest usable climb)")
    parser.add_argument("--share", action="store_true",
                        help="show viser's Share button, which offers a public address through "
                             "viser's relay (off: the server stays on --host)")
    parser.add_argument("--classroom", action="store_true",
                        help="classroom mode: print a lead link; the tab opened with it leads, "
                             "every other tab follows its time, tab, lesson and settings")
    parser.add_argument("--presets", type=Path, metavar="DIR",
                        help="also offer the presets (*.toml) of this folder")
    own = parser.add_mutually_exclusive_group()
    own.add_argument("--own", metavar="ICAO24",
                     help="wind filter, airborne mode: this aircraft's track is the own track")
    own.add_argument("--ground", metavar="LAT,LON",
                     help="wind filter, ground mode: a station here (default: the file's "
                          "reference point)")


class App:
    """A running server and its sessions, one per connected client."""

    def __init__(self, data: AppData, host: str = "127.0.0.1", port: int = 8080,
                 allow_origins: Sequence[str] = (), share: bool = False,
                 library: FlightLibrary | None = None, classroom: bool = False,
                 presets: dict[str, Preset] | None = None) -> None:
        self.data = data  # what a new tab opens
        self.library = library or FlightLibrary(particles=data.particles)
        self.default_file = self.library.add(data.flight.path, data=data)
        self.library.pin(self.default_file)  # what every new tab opens stays shared
        self._entries: dict[int, tuple[str, bool]] = {}  # client: (page origin, leads)
        self.sessions: dict[int, Session] = {}
        self.choices: dict[int, FileChoice] = {}  # each tab's Flight folder
        self._gone: set[int] = set()  # clients that left while their session was being built
        self._lock = threading.Lock()
        self.origins = OriginPolicy(host, allow_origins)
        self.presets = load_presets() if presets is None else presets
        self.classroom = Classroom() if classroom else None
        self.routes = Routes(self.classroom.token if self.classroom else None, self._tab_report)
        with checking_origin(self.origins), serving_links(self.routes):
            self.server = viser.ViserServer(host=host, port=port, label="viz-app",
                                            verbose=False)
        self.routes.port = self.server.get_port()  # the lead cookie is named for it
        self.handshakes = Handshakes(self.server)  # before _connect: it reads them
        self.uploads = UploadGate(self._upload_refused)  # transfers kept within the cap
        self._check_inputs(self.server.gui)
        self.server.gui.configure_theme(control_width="large", dark_mode=False,
                                        show_logo=False, show_share_button=share,
                                        brand_color=(31, 119, 180))
        # the panel holds plots: docked on the right (the scene is not covered), wider than
        # viser's "large" (400 px), still leaving most of a 1366 px screen to the scene
        self.server.gui.main_panel.dock_right()
        self.server.gui.main_panel.set_width(PANEL_PX)
        self._set_camera()
        self.compile_toast = CompileToast(self.server)  # the first run after an install
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    def _set_camera(self) -> None:
        """Where a new tab's camera starts (client.camera would wait for the browser)."""
        aim_camera(self.server.initial_camera, self.data.flight)

    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def lead_path(self) -> str | None:
        """The classroom's lead link's path (None: no classroom)."""
        return None if self.classroom is None else LEAD + self.classroom.token

    def _tools(self, client: viser.ClientHandle, name: str, start: ViewState,
               errors: list[str], expand: bool = False) -> Callable[[Session], ViewTools]:
        """The builder of a tab's links, presets and classroom part (on file ``name``;
        ``expand``: its folder open, e.g. for the note of the preset that opened the file)."""
        origin, lead = self._entries.get(client.client_id, ("", False))
        files = FileLink(name, self.default_file, self.library.names,
                         lambda n, v, preset: self._switch_view(client, n, v, preset))
        return lambda s: ViewTools(s, start, errors, origin=origin, presets=self.presets,
                                   classroom=self.classroom, lead=lead, files=files,
                                   expand=expand)

    def _switch_view(self, client: viser.ClientHandle, name: str, view: ViewState,
                     preset: str | None = None) -> None:
        """A link, preset or the lead names another file: open it, then the rest of ``view``
        (or the preset ``preset``, its note shown)."""
        def carry(_old: Session, new: Session) -> None:
            if new.tools is None:
                return
            if preset is not None:
                new.tools.choose_preset(preset)
            else:
                new.tools.apply_view(view)
        self.switch_file(client, name, carry=carry, expand_tools=True)  # its note in sight

    def _check_inputs(self, gui: viser.GuiApi) -> None:
        """Uploads and typed values checked as they arrive, before viser keeps them."""
        check_inputs(gui, self.uploads, self._value_refused)

    def _upload_refused(self, client_id: int, filename: str, reason: str) -> None:
        choice = self.choices.get(client_id)
        if choice is not None:
            choice.refuse(filename, reason)

    def _value_refused(self, client_id: int, text: str) -> None:
        session = self.sessions.get(client_id)
        if session is not None:
            session.guard.refuse(text)

    def _tab_report(self, nonce: str, label: str) -> bool:
        with self._lock:
            sessions = list(self.sessions.values())
        return any(s.tools.tab.report(label) for s in sessions
                   if s.tools is not None and s.tools.tab.nonce == nonce)

    def _connect(self, client: viser.ClientHandle) -> None:
        """A new tab: on the file, time, tab and settings of its link (its handshake's path),
        leading the class when its cookie holds the token."""
        self._check_inputs(client.gui)  # before the tab has any control
        self.compile_toast.joined(client)
        request = self.handshakes.pop(client.client_id)
        query = view_query(request.path) if request is not None else None
        start, errors = decode(query) if query else (ViewState(), [])
        lead = (self.classroom is not None and request is not None
                and same_token(lead_cookie(request.headers, self.port),
                                   self.classroom.token))
        self._entries[client.client_id] = (page_origin(request), lead)
        data, name = self.data, self.default_file
        if start.file is not None and start.file != name:
            if start.file in self.library.names():
                try:
                    data, name = self.library.get(start.file), start.file
                except (ValueError, OSError) as exc:
                    errors.append(f"file={start.file}: not opened ({exc})")
            else:
                errors.append(f"file={start.file}: not one of this server's files")
        self._start(client, data, name, None, start.without("file"), errors)

    def _start(self, client: viser.ClientHandle, data: AppData, name: str, own: str | None,
               start: ViewState | None = None, errors: list[str] | None = None,
               expand_tools: bool = False) -> Session | None:
        """A new session of ``client`` on ``data`` (file ``name``, own track ``own``), opening
        on ``start`` (a link's view; ``errors``: what the link refused)."""
        try:
            session = Session(data, client, self.server,
                              tools=self._tools(client, name, start or ViewState(),
                                                errors or [], expand_tools))
            choice = FileChoice(client, self.library, name, own, session, self.switch_file,
                                self.uploads)
        except Exception:  # the other tabs and the server go on
            log.exception("session of client %s failed to start", client.client_id)
            return None
        with self._lock:
            gone = client.client_id in self._gone
            self._gone.discard(client.client_id)
            if not gone:
                self.sessions[client.client_id] = session
                self.choices[client.client_id] = choice
        if gone:
            session.close()
        return None if gone else session

    # --- switching a tab's file (the tab's GUI and scene are rebuilt; other tabs go on) -------

    def switch_file(self, client: viser.ClientHandle, name: str, own: str | None = None,
                    carry: Callable[[Session, Session], None] | None = None,
                    expand_tools: bool = False) -> Session | None:
        """Open ``name`` (a name of :attr:`library`) with own track ``own`` in ``client``'s tab.

        The file is loaded (with progress in a notification) before anything of the tab is
        touched: a bad file leaves the tab on its file, with the one-line error shown, and
        returns None. Otherwise the tab's session is closed, its GUI and scene reset, and a new
        session started on the file; ``carry(old, new)`` then moves state across (e.g. the
        time). Returns the new session; None when the file did not open (the tab untouched)
        or its session failed to start (the tab is then rebuilt on what it showed)."""
        note = client.add_notification(f"Opening {name}", "…", loading=True,
                                       with_close_button=False)
        try:
            data = self.library.get(name, own, progress=lambda text: setattr(note, "body", text))
        except (ValueError, OSError) as exc:  # FlightDataError, ParameterError: one line
            note.remove()
            client.add_notification(f"{name} not opened", str(exc), color="red",
                                    auto_close_seconds=12.0)
            return None
        note.body = "building the scene and the panels…"
        with self._lock:
            old = self.sessions.pop(client.client_id, None)
            old_choice = self.choices.pop(client.client_id, None)
        if old is not None:
            old.close()
        if old_choice is not None:
            old_choice.close()
        client.gui.reset()
        client.scene.reset()
        aim_camera(client.camera, data.flight)
        new = self._start(client, data, name, own, expand_tools=expand_tools)
        if new is None and old is not None and old_choice is not None \
                and client.client_id in self.server.get_clients():  # back to what it showed
            client.gui.reset()
            client.scene.reset()
            self._start(client, old.app, old_choice.name, old_choice.own_key)
        note.remove()
        if new is not None and old is not None and carry is not None:
            carry(old, new)
        return new

    def _disconnect(self, client: viser.ClientHandle) -> None:
        self.compile_toast.left(client)
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
            self.choices.pop(client.client_id, None)
            self._entries.pop(client.client_id, None)
            if session is None:
                self._gone.add(client.client_id)
        self.library.forget_owner(client.client_id)
        self.uploads.forget(client.client_id)
        if session is not None:
            session.close()
        # glibc keeps the freed pages of a session's threads in their arenas: give them back
        release_freed_memory()

    def stop(self) -> None:
        if self.classroom is not None:
            self.classroom.close()
        with self._lock:
            for s in self.sessions.values():
                s.close()
            self.sessions.clear()
        self.compile_toast.close()
        self.server.stop()
        self.library.close()


def build_app(args: argparse.Namespace) -> App:
    """Load the flight (errors before any server starts) and start the server."""
    _check_host(args.host)
    check_particles(getattr(args, "particles", TAB_PARTICLES))
    flight = load_flight(args.flight, progress=ProgressBar(1, "decoding Mode-S frames"))
    own = own_track_from_args(args, flight)
    data = AppData.load(flight, own, target=getattr(args, "target", None),
                        aircraft=getattr(args, "aircraft", None),
                        particles=getattr(args, "particles", TAB_PARTICLES))
    presets = load_presets(getattr(args, "presets", None))
    library = FlightLibrary(particles=data.particles)
    library.add(args.flight, target=getattr(args, "target", None),
                aircraft=getattr(args, "aircraft", None), own=own, data=data)
    library.add_samples()
    return App(data, host=args.host, port=args.port,
               allow_origins=getattr(args, "allow_origin", ()) or (),
               share=bool(getattr(args, "share", False)), library=library,
               classroom=bool(getattr(args, "classroom", False)), presets=presets)


def reachable_url(host: str, port: int) -> str:
    """The address a browser opens: localhost, the host given, or (for a wildcard) this
    machine's address on its network."""
    if is_loopback(host):
        return f"http://localhost:{port}"
    if host in ("0.0.0.0", "::", ""):
        host = primary_address() or socket.gethostname()
    return f"http://[{host}]:{port}" if ":" in host else f"http://{host}:{port}"


def exposure_warning(host: str, port: int) -> str | None:
    """The warning printed when the server listens beyond this machine."""
    if is_loopback(host):
        return None
    who = ("every machine that can reach this one on any of its networks" if host in
           ("0.0.0.0", "::", "") else f"every machine that can reach {host}")
    return (f"viz-app: warning: --host {host}: {who} can open the app at "
            f"{reachable_url(host, port)}, see the flight file and use this machine's CPU; "
            f"there is no password. Use --host 127.0.0.1 to keep it to this machine.")


def serve(args: argparse.Namespace) -> int:
    limit_arenas()  # before the server's threads start
    t0 = time.perf_counter()
    app = build_app(args)
    d = app.data
    print(f"{d.flight.report()}")
    warning = exposure_warning(args.host, app.port)
    if warning:
        print(warning, file=sys.stderr, flush=True)
    print(f"viz-app: ready in {time.perf_counter() - t0:.1f} s at "
          f"{reachable_url(args.host, app.port)}"
          + (f" (port {args.port} was busy)" if app.port != args.port else "")
          + (f"; mass target {d.target}" if d.target else f"; {d.mass_note}")
          + " — Ctrl-C to stop", flush=True)
    if app.lead_path is not None:
        print(f"viz-app: classroom mode: open {reachable_url(args.host, app.port)}"
              f"{app.lead_path} in your own browser to lead (keep it to yourself: whoever "
              f"opens it leads); students open {reachable_url(args.host, app.port)}",
              flush=True)
    def stop_on_sigterm(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # a terminated server stops as cleanly as on Ctrl-C

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, stop_on_sigterm)
    try:
        while True:
            time.sleep(3600)
    finally:
        app.stop()
