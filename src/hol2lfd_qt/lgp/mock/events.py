"""The mock Bridge's event stream: a WebSocket at ``ws://127.0.0.1:<port>/event_source``.

As Bridge's (docs/looking_glass.md, "Bridge's event stream"): a client connects, sends
the text ``{"subscribe_orchestration_events": "<orchestration>"}``, then receives one JSON
text frame per event, shaped like the REST replies: ``{name, orchestration, payload:
{name, type: "VARIANT_MAP", value: {event, message, …fields}}, status}``, every field a
typed node ``{name, type, value}``. Events go to the clients subscribed to the
orchestration they belong to (monitor events to every subscriber).
"""

from __future__ import annotations

import json
import queue
import socket
import threading
import time
from typing import Any

from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.lgp.ws import TEXT, Connection, WebSocketError, server_handshake

PATH = "/event_source"
#: How long an event waits for a just-connected client's subscription (seconds).
SETTLE_S = 1.0
#: Bridge's own event port.
BRIDGE_EVENT_PORT = 9724
#: Types of the event fields, as Bridge sends them (others are WSTRING).
FIELD_TYPES = {
    "index": "UNSIGNED_INT",
    "head_index": "UNSIGNED_INT",
    "width": "UNSIGNED_INT",
    "height": "UNSIGNED_INT",
    "x": "INT",
    "y": "INT",
    "progress": "FLOAT",
}


def event_frame(event: str, orchestration: str, fields: dict[str, Any], message: str = "") -> dict:
    """One event as Bridge frames it.

    Parameters
    ----------
    event : str
        The event name ("New Item Playing", "Progress Update", ...).
    orchestration : str
        The orchestration it belongs to ("" for monitor events).
    fields : dict
        The event's fields (plain values; typed here).
    message : str
        The human-readable ``message`` field.

    Returns
    -------
    dict
    """
    value = {
        "event": {"name": "event", "type": "WSTRING", "value": event},
        "message": {"name": "message", "type": "WSTRING", "value": message or event},
    }
    for key, raw in fields.items():
        kind = FIELD_TYPES.get(key, "WSTRING")
        value[key] = {"name": key, "type": kind, "value": raw if kind != "WSTRING" else str(raw)}
    return {
        "name": "event",
        "orchestration": {"name": "orchestration", "type": "WSTRING", "value": orchestration},
        "payload": {"name": "payload", "type": "VARIANT_MAP", "value": value},
        "status": {"name": "status", "type": "WSTRING", "value": "Completion"},
    }


class _Subscriber:
    def __init__(self, conn: Connection):
        self.conn = conn
        self.since = time.monotonic()
        self.orchestration: str | None = None
        self.outbox: queue.Queue[bytes | None] = queue.Queue()


class EventSource:
    """WebSocket event source on 127.0.0.1, serving from threads.

    Parameters
    ----------
    port : int
        0 (default): a free port; Bridge's own is 9724.
    """

    def __init__(self, port: int = 0):
        self.port = int(port)
        self.address = ""
        self.sent: list[dict] = []  # every event emitted, in order
        self.subscriptions: list[str] = []
        self._subs: list[_Subscriber] = []
        self._lock = threading.Lock()
        self._subscribed = threading.Condition(self._lock)
        self._sock: socket.socket | None = None
        self._threads: list[threading.Thread] = []
        self._stopping = threading.Event()

    def start(self) -> EventSource:
        """Listen on 127.0.0.1:``port`` and accept from a thread.

        Returns
        -------
        EventSource
            ``self``.

        Raises
        ------
        DeviceError
            If the port is taken.
        """
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if self.port:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind(("127.0.0.1", self.port))
        except OSError as err:
            sock.close()
            raise DeviceError(
                f"mock Bridge event stream cannot listen on 127.0.0.1:{self.port}: {err}",
                transport="bridge",
            ) from err
        sock.listen(16)
        sock.settimeout(0.1)
        self._sock = sock
        self.address = f"ws://127.0.0.1:{sock.getsockname()[1]}{PATH}"
        self._spawn(self._accept_loop, "MockBridgeEvents")
        return self

    def _spawn(self, target, name: str, *args) -> None:
        thread = threading.Thread(target=target, args=args, daemon=True, name=name)
        self._threads.append(thread)
        thread.start()

    def stop(self) -> None:
        """Close every subscriber and the listening socket."""
        self._stopping.set()
        with self._lock:
            subs, self._subs = self._subs, []
        for sub in subs:
            sub.outbox.put(None)
            sub.conn.abort()
        for thread in self._threads:
            thread.join(timeout=5)
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def _accept_loop(self) -> None:
        while not self._stopping.is_set():
            try:
                sock, _ = self._sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            self._spawn(self._serve, "MockBridgeEventsClient", sock)

    def _serve(self, sock: socket.socket) -> None:
        conn = Connection(sock, masked=False)
        if not server_handshake(conn, path=PATH, deadline=time.monotonic() + 5):
            return
        sub = _Subscriber(conn)
        with self._lock:
            self._subs.append(sub)
        writer = threading.Thread(target=self._write, args=(sub,), daemon=True)
        writer.start()
        try:
            while not self._stopping.is_set():
                try:
                    opcode, data = conn.read_message()  # stop() unblocks it
                except WebSocketError:
                    break
                if opcode == TEXT:
                    self._subscribe(sub, data)
        finally:
            with self._lock:
                if sub in self._subs:
                    self._subs.remove(sub)
            sub.outbox.put(None)
            writer.join(timeout=5)
            conn.close()

    def _subscribe(self, sub: _Subscriber, data: bytes) -> None:
        try:
            message = json.loads(data)
        except (ValueError, RecursionError):
            return
        if isinstance(message, dict) and isinstance(
            message.get("subscribe_orchestration_events"), str
        ):
            with self._subscribed:
                sub.orchestration = message["subscribe_orchestration_events"]
                self.subscriptions.append(sub.orchestration)
                self._subscribed.notify_all()

    @staticmethod
    def _write(sub: _Subscriber) -> None:
        while True:
            data = sub.outbox.get()
            if data is None:
                return
            try:
                sub.conn.send(data, TEXT)
            except WebSocketError:
                return

    def subscribers(self, orchestration: str | None = None) -> int:
        """How many clients are subscribed.

        Parameters
        ----------
        orchestration : str, optional
            Only those subscribed to it (None: to any).

        Returns
        -------
        int
        """
        with self._lock:
            return sum(
                s.orchestration is not None and orchestration in (None, s.orchestration)
                for s in self._subs
            )

    def emit(self, event: str, orchestration: str, message: str = "", **fields) -> dict:
        """Send one event to the subscribers of ``orchestration`` ("": to every one).

        Parameters
        ----------
        event : str
        orchestration : str
        message : str
        **fields
            The event's fields (see :func:`event_frame`).

        Returns
        -------
        dict
            The frame sent.
        """
        frame = event_frame(event, orchestration, fields, message)
        data = json.dumps(frame).encode("utf-8")
        with self._subscribed:
            # a client that has just connected sends its subscription next: give it a
            # moment (one second from its connection) so it does not miss this event
            self._subscribed.wait_for(self._settled, timeout=SETTLE_S)
            self.sent.append(frame)
            for sub in self._subs:
                if sub.orchestration is not None and orchestration in ("", sub.orchestration):
                    sub.outbox.put(data)
        return frame

    def _settled(self) -> bool:
        now = time.monotonic()
        return all(s.orchestration is not None or now - s.since > SETTLE_S for s in self._subs)

    @property
    def names(self) -> list[str]:
        """The names of the events emitted, in order."""
        return [f["payload"]["value"]["event"]["value"] for f in self.sent]
