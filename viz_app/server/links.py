"""Deep links and the classroom's lead link, over viser's own HTTP and websocket server.

viser gives a session no page URL, but its web client opens its websocket at the page's own
address with the query cut off and the path kept (``http://h:8080/view/t=300`` connects to
``ws://h:8080/view/t=300``). So a deep link carries its view in the path,
``/view/t=300&tab=mass&alpha=3``: :class:`Routes` serves viser's page there, and the
handshake of that page's websocket brings the path back to the server. ``/?t=300&…`` is
redirected to ``/view/t=300&…``.

Which handshake a client came with: :func:`serving_links` wraps ``websockets.asyncio.server.
serve`` while viser starts, so that each connection's handler first stores its handshake
:class:`Request` (path, Host, Origin, Cookie) in a context variable. viser registers the client
and runs its connect callbacks in tasks started from that handler, which inherit the variable;
:class:`Handshakes` reads it in an async connect callback and keeps it by ``client_id``. (The
test ``test_two_links_at_once`` fails should a viser version run them elsewhere.)

Classroom mode: ``/lead/<token>`` with the server's token sets an HttpOnly cookie named for
the server's port (``viz_app_lead_8080``: a host's cookies are shared by its ports) and sends
the browser to ``/``: the lead's address bar (perhaps on a projector) never shows the token,
and a tab whose handshake carries the cookie leads. ``/tab/<nonce>/<label>`` is how a page
says which tab it shows (:mod:`viz_app.server.active_tab`); it answers 204.
"""

from __future__ import annotations

import contextlib
import contextvars
import hmac
import http
import logging
import threading
from collections.abc import Callable, Iterator
from http.cookies import CookieError, SimpleCookie
from typing import Any
from urllib.parse import quote, unquote

import viser
import websockets.asyncio.server as ws_server
from websockets.datastructures import Headers
from websockets.http11 import Request, Response

from viz_app.server.view_state import KEYS

log = logging.getLogger("viz_app")

VIEW, LEAD, TAB = "/view/", "/lead/", "/tab/"
LEAD_COOKIE = "viz_app_lead"  # + "_<port>": cookies are shared by every port of a host


def lead_cookie_name(port: int | None) -> str:
    """The lead cookie of the server on ``port``: another server of the same host (another
    viz-app, or any page on another port of 127.0.0.1) neither overwrites nor reuses it."""
    return LEAD_COOKIE if port is None else f"{LEAD_COOKIE}_{port}"
_HANDSHAKE: contextvars.ContextVar[Request | None] = contextvars.ContextVar(
    "viz_app_handshake", default=None)


def _response(status: http.HTTPStatus, body: bytes = b"", **headers: str) -> Response:
    h = Headers([("Content-Length", str(len(body))), ("Content-Type", "text/plain"),
                 *((k.replace("_", "-"), v) for k, v in headers.items())])
    return Response(status.value, status.phrase, h, body)


def view_query(path: str) -> str | None:
    """The view a handshake or page path carries (``/view/<query>``), or None."""
    if not path.startswith(VIEW):
        return None
    return unquote(path[len(VIEW):].split("?", 1)[0])


def lead_cookie(headers: Headers, port: int | None = None) -> str | None:
    """The lead token a request's cookies carry for the server on ``port``, or None."""
    name = lead_cookie_name(port)
    for text in headers.get_all("Cookie"):
        try:
            jar = SimpleCookie(text)
        except CookieError:
            continue
        if name in jar:
            return jar[name].value
    return None


def same_token(given: str | None, token: str | None) -> bool:
    """Whether ``given`` is the classroom token (in constant time; no token: never)."""
    return bool(token) and given is not None and hmac.compare_digest(
        given.encode(), str(token).encode())


class Routes:
    """The HTTP answers added before viser's own (see the module docstring)."""

    def __init__(self, token: str | None = None,
                 tab_report: Callable[[str, str], bool] | None = None) -> None:
        self.token = token
        self.tab_report = tab_report
        self.port: int | None = None  # the server's, once it listens (the lead cookie's name)

    def answer(self, request: Request) -> Request | Response | None:
        """A response, a request for viser to answer instead, or None (viser's own)."""
        path, _, query = request.path.partition("?")
        if path.startswith(VIEW) or path == VIEW.rstrip("/"):
            return Request("/", request.headers)  # viser's page, which connects back here
        if path.startswith(LEAD):
            if not same_token(unquote(path[len(LEAD):]), self.token):
                return _response(http.HTTPStatus.FORBIDDEN,
                                 b"viz-app: this is not the classroom's lead link\n")
            cookie = (f"{lead_cookie_name(self.port)}={self.token}; Path=/; HttpOnly; "
                      "SameSite=Strict")
            return _response(http.HTTPStatus.SEE_OTHER, Location="/", Set_Cookie=cookie,
                             Cache_Control="no-store")
        if path.startswith(TAB):
            nonce, _, label = path[len(TAB):].partition("/")
            ok = self.tab_report is not None and self.tab_report(nonce, unquote(label))
            return _response(http.HTTPStatus.NO_CONTENT if ok else http.HTTPStatus.NOT_FOUND)
        if path in ("", "/") and query and any(
                part.split("=", 1)[0] in KEYS for part in query.split("&")):
            return _response(http.HTTPStatus.FOUND, Location=VIEW + quote(query, safe="=&:,"))
        return None

    def process_request(self, inner: Callable[..., Any] | None
                        ) -> Callable[[Any, Request], Any]:
        def route(connection: Any, request: Request) -> Any:
            if request.headers.get("Upgrade", "").lower() != "websocket":
                out = self.answer(request)
                if isinstance(out, Response):
                    return not_framable(out)
                if out is not None:
                    request = out
            answer = inner(connection, request) if inner is not None else None
            return not_framable(answer) if isinstance(answer, Response) else answer
        return route


def not_framable(response: Response) -> Response:
    """No other page may put this one in a frame (clickjacking): both the old header and the
    Content-Security-Policy directive that replaced it, on every HTTP answer."""
    response.headers["X-Frame-Options"] = "DENY"
    response.headers["Content-Security-Policy"] = "frame-ancestors 'self'"
    return response


def _remembering(handler: Callable[[Any], Any]) -> Callable[[Any], Any]:
    async def handle(connection: Any) -> None:
        _HANDSHAKE.set(getattr(connection, "request", None))
        await handler(connection)
    return handle


_PATCH_LOCK = threading.Lock()


@contextlib.contextmanager
def serving_links(routes: Routes) -> Iterator[None]:
    """While the block runs, websockets servers that start answer ``routes`` and remember
    each connection's handshake."""
    with _PATCH_LOCK:
        original = ws_server.serve

        def serve(handler: Any, *args: Any, **kwargs: Any) -> Any:
            kwargs["process_request"] = routes.process_request(kwargs.get("process_request"))
            return original(_remembering(handler), *args, **kwargs)

        ws_server.serve = serve  # type: ignore[assignment]
        try:
            yield
        finally:
            ws_server.serve = original  # type: ignore[misc]


class Handshakes:
    """The handshake request of each connected client (register before other callbacks)."""

    def __init__(self, server: viser.ViserServer) -> None:
        self._lock = threading.Lock()
        self._by_client: dict[int, Request] = {}
        server.on_client_connect(self._remember)

    async def _remember(self, client: viser.ClientHandle) -> None:
        request = _HANDSHAKE.get()
        if request is not None:
            with self._lock:
                self._by_client[client.client_id] = request

    def pop(self, client_id: int) -> Request | None:
        with self._lock:
            return self._by_client.pop(client_id, None)


def page_origin(request: Request | None) -> str:
    """``scheme://host:port`` the page was loaded from (its Origin, else its Host)."""
    if request is None:
        return ""
    origin = request.headers.get("Origin")
    if origin:
        return origin.rstrip("/")
    host = request.headers.get("Host")
    return f"http://{host}" if host else ""
