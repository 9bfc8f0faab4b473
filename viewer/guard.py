"""What a browser may change on the server: input values, checked; nothing else.

viser applies a client's ``GuiUpdateMessage`` to the element's server state
field by field (``setattr`` on whatever names the message carries) and
converts the value with the type of the old one.  So any page or script that
reaches the port could send ``{"removed": true}`` to the Ram button and
disable it for every tab until a restart, or a string to a slider and print
a server traceback.  The viewer's GUI is shared by every tab, so that is
one tab breaking the others.

:class:`MessageGuard` replaces viser's handler for that message with one
that passes on only ``{"value": v}`` for an element the viewer registered,
while it is enabled, with a value of the right type and range (a button:
``true``; a text box: a short string; a dropdown: one of its options; a
slider: a finite number inside it).  Everything else is dropped and counted.
The upload and form messages are unhandled (the viewer has neither).  Any
other failure inside viser's message handling is reported as one line on
stderr instead of a traceback.

This reaches into viser's internals (``_websock_server``, the GUI's
``_handle_gui_updates``), because viser has no public hook for incoming
messages; :func:`install` checks they are there and the tests check the
guard works with the installed viser.  The trust model is in the README:
the viewer listens on loopback by default and serves one user; whoever can
reach its port can run rams and change the inputs, but cannot change the
GUI's structure or stop the server.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Callable
from typing import Any

from viser import _messages

__all__ = ["MessageGuard", "button", "choice", "number", "text"]

Check = Callable[[Any], bool]


def button(value: Any) -> bool:
    return value is True


def text(max_len: int = 200) -> Check:
    return lambda v: isinstance(v, str) and len(v) <= max_len


def choice(options: tuple[str, ...]) -> Check:
    return lambda v: isinstance(v, str) and v in options


def number(lo: float, hi: float) -> Check:
    def check(v: Any) -> bool:
        return (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                and lo <= v <= hi)
    return check


_UNUSED = ("FileTransferStartUpload", "FileTransferPart", "GuiFormSubmitMessage",
           "GuiFormDirtyMessage", "GuiButtonHoldMessage")


class MessageGuard:
    """Filters the GUI messages browsers send to ``server`` (a ``viser.ViserServer``)."""

    def __init__(self, server: Any):
        self.server = server
        self._rules: dict[str, tuple[Any, Check]] = {}
        self.dropped = 0
        self.passed = 0
        self.errors: list[str] = []
        self._last_said = 0.0
        self._original: Callable | None = None
        self._install()

    # -- registering what may change

    def allow(self, handle: Any, check: Check) -> Any:
        """Let browsers set ``handle``'s value when ``check(value)`` holds."""
        self._rules[handle._impl.uuid] = (handle, check)
        return handle

    # -- the handler

    def _install(self) -> None:
        ws = getattr(self.server, "_websock_server", None)
        gui_updates = getattr(self.server.gui, "_handle_gui_updates", None)
        if ws is None or gui_updates is None or not hasattr(ws, "register_handler"):
            raise RuntimeError("this viser has no GUI message handler to guard; "
                               "see viewer/guard.py")
        ws.unregister_handler(_messages.GuiUpdateMessage, gui_updates)
        self._original = gui_updates
        ws.register_handler(_messages.GuiUpdateMessage, self._on_update)
        handlers = getattr(ws, "_incoming_handlers", {})
        for name in _UNUSED:
            cls = getattr(_messages, name, None)
            if cls is not None and cls in handlers:
                ws.unregister_handler(cls)
        # A connection that is not a websocket (a port probe), or a message that does
        # not decode, ends in websockets' logger with a traceback; nothing to say there.
        logging.getLogger("websockets.server").setLevel(logging.CRITICAL)
        loop = self.server.get_event_loop()
        loop.call_soon_threadsafe(loop.set_exception_handler, self._loop_error)

    def accepts(self, message: Any) -> bool:
        rule = self._rules.get(getattr(message, "uuid", None))
        updates = getattr(message, "updates", None)
        if rule is None or not isinstance(updates, dict) or list(updates) != ["value"]:
            return False
        handle, check = rule
        try:
            if handle.disabled or not handle.visible:
                return False
            return bool(check(updates["value"]))
        except Exception:  # noqa: BLE001 - a check must never raise into viser
            return False

    async def _on_update(self, client_id: Any, message: Any) -> None:
        if not self.accepts(message):
            self.dropped += 1
            return
        self.passed += 1
        try:
            await self._original(client_id, message)
        except Exception as err:  # noqa: BLE001 - one line, the server goes on
            self._say(f"ignored a GUI message it could not apply ({type(err).__name__})")

    def _loop_error(self, loop: Any, context: dict) -> None:
        err = context.get("exception")
        what = f"{type(err).__name__}: {err}" if err is not None else context.get("message", "")
        self._say(f"ignored a failure in a browser connection ({str(what)[:120]})")

    def _say(self, line: str) -> None:
        self.errors.append(line)
        del self.errors[:-20]
        now = time.monotonic()
        if now - self._last_said >= 1.0:   # a flood of bad messages is one line a second
            self._last_said = now
            print(f"rammer-mj view: {line}", file=sys.stderr, flush=True)
