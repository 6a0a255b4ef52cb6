"""Who may open the app's websocket: pages served by this server, or origins the user lists.

A browser sends the page's ``Origin`` with every websocket handshake, and websockets are not
covered by the same-origin policy: without this check any web page open in the user's browser
could connect to a running viz-app, read the flight and stall it. A handshake is accepted
when its ``Host`` is a name of this server (which also defeats DNS rebinding, where a foreign
name points at 127.0.0.1) and its ``Origin`` is ``http://`` + that ``Host``, or when its Origin
is in the user's ``--allow-origin`` list. A handshake without Origin is not a browser's and is
accepted (such a client could send any Origin it liked).

viser 1.1 builds its ``websockets`` server inside a closure; :func:`checking_origin` wraps
``websockets.asyncio.server.serve`` while the server starts so that its ``process_request``
first answers a refused handshake with 403 Forbidden.
"""

from __future__ import annotations

import contextlib
import http
import ipaddress
import logging
import socket
import threading
from collections.abc import Callable, Iterable, Iterator
from typing import Any
from urllib.parse import urlsplit

import websockets.asyncio.server as ws_server
from websockets.datastructures import Headers
from websockets.http11 import Request, Response

log = logging.getLogger("viz_app")
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1", "[::1]"})
WILDCARDS = frozenset({"0.0.0.0", "::", ""})


def is_loopback(host: str) -> bool:
    if host.strip("[]") in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        try:
            return all(ipaddress.ip_address(info[4][0]).is_loopback
                       for info in socket.getaddrinfo(host, None))
        except (OSError, ValueError):
            return False


def primary_address() -> str | None:
    """The address other machines reach this one at (the source of the default route)."""
    for target, family in (("10.255.255.255", socket.AF_INET), ("fd00::1", socket.AF_INET6)):
        try:
            with socket.socket(family, socket.SOCK_DGRAM) as s:
                s.connect((target, 1))  # UDP: chooses a route, sends nothing
                return str(s.getsockname()[0])
        except OSError:
            continue
    return None


def own_names(host: str) -> set[str]:
    """Names and addresses (lower case, IPv6 without brackets) under which the server is met."""
    names = {host.strip("[]").lower()}
    if host in WILDCARDS:
        names.discard(host)
        hostname = socket.gethostname()
        names |= {hostname.lower(), socket.getfqdn().lower()}
        with contextlib.suppress(OSError):
            names |= {str(i[4][0]).lower() for i in socket.getaddrinfo(hostname, None)}
        if (addr := primary_address()) is not None:
            names.add(addr.lower())
    if host in WILDCARDS or is_loopback(host):
        names |= {n.strip("[]") for n in LOOPBACK_NAMES}
    return names


def _split_host(hostport: str) -> tuple[str, str]:
    parts = urlsplit("//" + hostport)
    try:
        port = "" if parts.port is None else str(parts.port)
    except ValueError:
        port = "?"
    return (parts.hostname or "").lower(), port


class OriginPolicy:
    """The decision of one server (see the module docstring)."""

    def __init__(self, host: str, allowed: Iterable[str] = ()) -> None:
        self.names = own_names(host)
        self.allowed = {normalise_origin(o) for o in allowed}
        self.refused = 0

    def accepts(self, headers: Headers | dict[str, str]) -> bool:
        origins, hosts = _all(headers, "Origin"), _all(headers, "Host")
        if not origins:
            return True
        if len(origins) > 1 or len(hosts) != 1:
            return False
        origin = origins[0].strip().lower().rstrip("/")
        if origin in self.allowed:
            return True
        host, port = _split_host(hosts[0])
        if host not in self.names:
            return False
        parts = urlsplit(origin)
        try:
            o_port = "" if parts.port is None else str(parts.port)
        except ValueError:
            return False
        return parts.scheme in ("http", "https") and (parts.hostname or "") == host \
            and o_port == port

    def process_request(self, inner: Callable[..., Any] | None
                        ) -> Callable[[Any, Request], Any]:
        def check(connection: Any, request: Request) -> Any:
            if request.headers.get("Upgrade", "").lower() == "websocket" \
                    and not self.accepts(request.headers):
                self.refused += 1
                log.warning("refused a websocket from Origin %s (Host %s)",
                            request.headers.get("Origin"), request.headers.get("Host"))
                return Response(http.HTTPStatus.FORBIDDEN, "Forbidden", Headers(),
                                b"viz-app: this page's origin may not connect\n")
            return inner(connection, request) if inner is not None else None
        return check


def _all(headers: Headers | dict[str, str], name: str) -> list[str]:
    if isinstance(headers, Headers):
        return headers.get_all(name)
    return [v for k, v in headers.items() if k.lower() == name.lower()]


def normalise_origin(text: str) -> str:
    """``http://host:port`` in lower case; ValueError when it is not such an origin."""
    parts = urlsplit(text.strip().lower().rstrip("/"))
    if parts.scheme not in ("http", "https") or not parts.hostname or parts.path \
            or parts.query:
        raise ValueError(f"{text!r} is not an origin such as http://example.org:8080")
    return f"{parts.scheme}://{parts.netloc}"


_PATCH_LOCK = threading.Lock()


@contextlib.contextmanager
def checking_origin(policy: OriginPolicy) -> Iterator[None]:
    """While the block runs, websockets servers that start check ``policy`` first."""
    with _PATCH_LOCK:
        original = ws_server.serve

        def serve(*args: Any, **kwargs: Any) -> Any:
            kwargs["process_request"] = policy.process_request(kwargs.get("process_request"))
            return original(*args, **kwargs)

        ws_server.serve = serve  # type: ignore[assignment,misc]
        try:
            yield
        finally:
            ws_server.serve = original  # type: ignore[misc]
