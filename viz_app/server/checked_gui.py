"""A GUI whose file transfers and typed values are checked before viser keeps them.

viser (1.1) has no hook for either: its GUI (``viser.GuiApi``, the server's and each tab's
``client.gui``) registers its own handlers for the messages a browser sends, stores what they
carry, and only then runs the app's callbacks. :func:`check_inputs` makes a GUI a
:class:`CheckedGui` (the same object, of a subclass) before it has any control, and puts three
checked handlers in place of viser's, which they call for what they let through:

- file transfers (``FileTransferStartUpload``, ``FileTransferPart``): the server's
  :class:`viz_app.server.upload_limits.UploadGate` decides, through the few methods below
  (which upload buttons there are, the parts viser holds, dropping them, holding the
  acknowledgement of a last part, ending the browser's upload notice);
- values (``GuiUpdateMessage``): one outside the control's range, or one no control of the
  page offers, is never stored (:mod:`viz_app.server.typed_values`); the box is put back and
  ``refused_value(client_id, text)`` tells the tab. An update of anything but a value is
  refused too.

This module and the subclass are the app's one seam into viser's transfers: they name viser
1.1's handlers, its transfer state and three of its message classes (looked up by their wire
names, :func:`wire`), and ``tests/viz_app/server/test_upload_limits.py`` checks them on the
viser in use.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
from collections.abc import Callable, Iterator
from typing import Any, cast

import viser
from viser.infra import ClientId, Message

from viz_app.server.typed_values import not_offered, out_of_range
from viz_app.server.upload_limits import UploadGate

RefusedValue = Callable[[int, str], None]  # (client id, "R_alt = 100.0 is outside 0.25..25.0")
REHIDE_S = 1.5  # the browser's upload notice is removed again this long after the first time


@functools.cache
def wire(name: str) -> Any:
    """viser's class of the message its wire protocol calls ``name`` (viser exports their base,
    ``viser.infra.Message``, not the classes)."""
    todo: list[type] = [Message]
    while todo:
        cls = todo.pop()
        if cls.__name__ == name:
            return cls
        todo += cls.__subclasses__()
    raise LookupError(f"viser {viser.__version__} has no message {name}")


class CheckedGui(viser.GuiApi):
    """A viser GUI with its transfers and values checked (made by :func:`check_inputs`)."""

    def install(self, uploads: UploadGate, refused_value: RefusedValue) -> None:
        """The checked handlers in place of viser's (before the GUI has a control)."""
        self._uploads, self._refused_value = uploads, refused_value
        conn = self._websock_interface
        swaps: tuple[tuple[str, Any, Any], ...] = (
            ("FileTransferStartUpload", self._handle_file_transfer_start, self._checked_start),
            ("FileTransferPart", self._handle_file_transfer_part, self._checked_part),
            ("GuiUpdateMessage", self._handle_gui_updates, self._checked_update))
        for name, old, new in swaps:
            conn.unregister_handler(wire(name), old)
            conn.register_handler(wire(name), new)

    # --- viser's handlers, checked (on the server's event loop) -------------------------------

    def _checked_start(self, client_id: ClientId, message: Any) -> None:
        self._uploads.start(self, client_id, message,
                            lambda: self._handle_file_transfer_start(client_id, message))

    def _checked_part(self, client_id: ClientId, message: Any) -> None:
        self._uploads.part(self, client_id, message,
                           lambda: self._handle_file_transfer_part(client_id, message))

    async def _checked_update(self, client_id: ClientId, message: Any) -> None:
        handle = self._gui_input_handle_from_uuid.get(message.uuid)
        if handle is not None:
            others = sorted(set(message.updates) - {"value"})
            if others:  # a browser sends values only: not the control's range or state
                label = getattr(handle, "label", "control")
                self._refused_value(client_id, f"{label}: {', '.join(others)} cannot "
                                               f"be changed from the page")
                return
        if handle is not None and "value" in message.updates:
            value = message.updates["value"]
            text = not_offered(handle, value) or out_of_range(handle, value)
            if text is not None:  # not stored; the box back to what the control keeps
                self.to_browser(client_id, dataclasses.replace(
                    message, updates={"value": handle.value}))
                self._refused_value(client_id, text)
                return
        await self._handle_gui_updates(client_id, message)

    # --- what the upload gate reads and does --------------------------------------------------

    def is_upload_button(self, uuid: str) -> bool:
        return isinstance(self._gui_input_handle_from_uuid.get(uuid),
                          viser.GuiUploadButtonHandle)

    def uuid_of(self, handle: object) -> str | None:
        """The uuid of this GUI's control ``handle`` (None: removed, or not this GUI's)."""
        return next((u for u, h in self._gui_input_handle_from_uuid.items() if h is handle),
                    None)

    def parts_held(self, transfer: str) -> dict[int, bytes] | None:
        """The parts viser holds for ``transfer`` by index (None: it holds no such transfer)."""
        state = self._current_file_upload_states.get(transfer)
        return None if state is None else cast(dict[int, bytes], state["parts"])

    def drop_transfer(self, transfer: str) -> None:
        """viser forgets ``transfer``; its parts are freed."""
        state = self._current_file_upload_states.pop(transfer, None)
        if state is not None:
            state["parts"].clear()

    @contextlib.contextmanager
    def holding_acks(self, transfer: str, into: list[Any]) -> Iterator[None]:
        """While the block runs, viser's acknowledgements of ``transfer`` go into ``into``
        instead of to the browser (everything else goes on as it would)."""
        conn = self._websock_interface
        own = "queue_message" in vars(conn)
        send = conn.queue_message
        ack = wire("FileTransferPartAck")

        def holding(message: Any) -> None:
            if isinstance(message, ack) and message.transfer_uuid == transfer:
                into.append(message)
            else:
                send(message)

        conn.queue_message = holding  # type: ignore[method-assign]
        try:
            yield
        finally:
            if own:
                conn.queue_message = send  # type: ignore[method-assign]
            else:
                del conn.queue_message

    def end_upload(self, client_id: int, component: str, transfer: str,
                   acks: list[Any] | None) -> None:
        """The browser's upload notice removed and its button given back: by ``acks`` (held
        ones of a file that was taken), else by one of 0 of -1 bytes, which the browser reads
        as neither going on nor "uploaded successfully"."""
        hide = wire("RemoveNotificationMessage")(uuid=f"upload-{transfer}")
        self.to_browser(client_id, hide)  # first: the browser then updates a notice that is gone
        for ack in acks or [wire("FileTransferPartAck")(
                source_component_uuid=component, transfer_uuid=transfer, transferred_bytes=0,
                total_bytes=-1)]:
            self.to_browser(client_id, ack)
        # a refusal at the start can reach the browser before it has shown its notice
        loop = self._event_loop
        loop.call_soon_threadsafe(loop.call_later, REHIDE_S, self.to_browser, client_id, hide)

    def to_browser(self, client_id: int, message: Message) -> None:
        """``message`` to the tab ``client_id`` only."""
        client = self._resolve_client(ClientId(client_id))
        if client is None:
            return
        if client.gui is self:
            self._websock_interface.queue_message(message)
        elif isinstance(client.gui, CheckedGui):  # this is the server's GUI: through the tab's
            client.gui.to_browser(client_id, message)


def check_inputs(gui: viser.GuiApi, uploads: UploadGate,
                 refused_value: RefusedValue) -> CheckedGui:
    """``gui`` with its transfers and values checked (call before it has any control)."""
    if isinstance(gui, CheckedGui):
        return gui
    gui.__class__ = CheckedGui
    checked = cast(CheckedGui, gui)
    checked.install(uploads, refused_value)
    return checked
