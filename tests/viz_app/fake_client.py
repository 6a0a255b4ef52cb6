"""A minimal viser websocket client for headless tests: connects, sends one camera message
(viser registers a client only after its first camera message) and drains what it receives."""

from __future__ import annotations

import threading

import msgspec.msgpack
import viser
from viser._messages import ViewerCameraMessage
from websockets.sync.client import ClientConnection, connect


class FakeClient:
    def __init__(self, port: int, path: str = "", cookie: str | None = None) -> None:
        """``path``: what the page's address gives the websocket (a deep link's ``/view/...``);
        ``cookie``: the Cookie header a browser would send (the classroom lead's)."""
        self.ws: ClientConnection = connect(
            f"ws://127.0.0.1:{port}{path}", subprotocols=[f"viser-v{viser.__version__}"],
            max_size=None, open_timeout=10,
            additional_headers={"Cookie": cookie} if cookie else None)
        self.received = 0
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()
        msg = ViewerCameraMessage(wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, -30.0, 20.0),
                                  fov=1.0, near=0.01, far=1000.0, image_height=720,
                                  image_width=1280, look_at=(0.0, 0.0, 0.0),
                                  up_direction=(0.0, 0.0, 1.0))
        self.ws.send(msgspec.msgpack.encode(msg.as_serializable_dict()))

    def _drain(self) -> None:
        try:
            while True:
                self.ws.recv()
                self.received += 1
        except Exception:
            return

    def close(self) -> None:
        self.ws.close()
