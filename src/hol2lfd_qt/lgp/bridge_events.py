"""Bridge's event stream, as a subscriber (docs/looking_glass.md, "Bridge's event stream").

:class:`BridgeEvents` opens ``ws://<host>:9724/event_source``, sends
``{"subscribe_orchestration_events": "<orchestration>"}`` and reads one JSON text frame
per event from a thread. Each frame is validated (size, depth, shape) and becomes a
:class:`BridgeEvent`; frames that fail are counted in ``rejected`` and dropped, never
raised in the reader. Listeners (:meth:`BridgeEvents.subscribe`) are called on the reader
thread, so a Qt page must hand them to its own thread (a queued signal); waiting is
:meth:`BridgeEvents.wait_for` and :meth:`BridgeEvents.iterate`.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlsplit

from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.io.jsontext import json_depth
from hol2lfd_qt.lgp.replies import unwrap
from hol2lfd_qt.lgp.ws import TEXT, WebSocketError, client_handshake

#: Bridge's own event port and path.
EVENT_PORT = 9724
EVENT_PATH = "/event_source"
#: Nesting an event frame may have (Bridge's are 4 deep).
MAX_EVENT_DEPTH = 16
#: Events kept in ``history``.
HISTORY = 4096
MONITOR_EVENTS = ("Monitor Connect", "Monitor Disconnect")
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BridgeEvent:
    """One event Bridge sent.

    Attributes
    ----------
    name : str
        ``payload.value.event.value``: "New Item Playing", "Progress Update", ...
    orchestration : str
        The orchestration it belongs to ("" or another for monitor events).
    fields : dict
        The other fields of ``payload.value``, unwrapped (``{"index": 0,
        "playlist_name": "hol2lfd_1a2b", "tag": ""}``), ``message`` included.
    seq : int
        Its position in the stream (0 for the first event heard).
    """

    name: str
    orchestration: str
    fields: dict = field(default_factory=dict)
    seq: int = 0

    @property
    def progress(self) -> float | None:
        """``progress`` (0..1) of a Progress event, else None."""
        value = self.fields.get("progress")
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        return float(value) if ok and 0 <= value <= 1 else None


def parse_event(raw: bytes | str, seq: int = 0) -> BridgeEvent:
    """Validate one event frame and read it.

    Parameters
    ----------
    raw : bytes or str
        The frame's text.
    seq : int
        Position in the stream.

    Returns
    -------
    BridgeEvent

    Raises
    ------
    DeviceError
        Not UTF-8 JSON, nested too deeply, or not ``{payload: {value: {event: {value:
        str}}}}`` (each level an object, the event name a string).
    """
    try:
        text = raw.decode("utf-8") if isinstance(raw, bytes) else raw
        if json_depth(text) > MAX_EVENT_DEPTH:
            raise DeviceError("Bridge event nested too deeply", transport="bridge")
        frame = json.loads(text)
    except (UnicodeDecodeError, ValueError, RecursionError) as err:
        raise DeviceError(f"Bridge event is not JSON text: {err}", transport="bridge") from err
    payload = frame.get("payload") if isinstance(frame, dict) else None
    value = payload.get("value") if isinstance(payload, dict) else None
    event = value.get("event") if isinstance(value, dict) else None
    name = event.get("value") if isinstance(event, dict) else None
    if not isinstance(name, str) or not name:
        raise DeviceError(
            "Bridge event without payload.value.event.value (a name)", transport="bridge"
        )
    orchestration = unwrap(frame.get("orchestration"))
    fields = {k: unwrap(v) for k, v in value.items() if k != "event"}
    return BridgeEvent(
        name=name,
        orchestration=orchestration if isinstance(orchestration, str) else "",
        fields=fields,
        seq=seq,
    )


def events_url_for(address: str) -> str:
    """Bridge's event stream next to a Bridge at ``address``: the same host, port 9724.

    Parameters
    ----------
    address : str
        The Bridge's URL (``http://localhost:33334``).

    Returns
    -------
    str
        ``ws://localhost:9724/event_source``.
    """
    host = urlsplit(address).hostname or "localhost"
    host = f"[{host}]" if ":" in host else host
    return f"ws://{host}:{EVENT_PORT}{EVENT_PATH}"


def _split_ws(url: str) -> tuple[str, int, str]:
    parts = urlsplit(url)
    try:
        port = parts.port
    except ValueError as err:
        raise DeviceError(
            f"Bridge event stream address {url!r}: {err}", transport="bridge"
        ) from err
    if parts.scheme != "ws" or not parts.hostname:
        raise DeviceError(
            f"Bridge event stream address {url!r}: expected ws://HOST[:PORT]/PATH",
            transport="bridge",
        )
    return parts.hostname, port or 80, parts.path or "/"


class BridgeEvents:
    """A subscription to Bridge's event stream for one orchestration.

    Parameters
    ----------
    url : str
        ``ws://localhost:9724/event_source`` (Bridge's), or a mock's.
    orchestration : str
        The token from ``enter_orchestration``; events of other orchestrations are dropped
        (monitor events are kept whatever their orchestration).
    timeout_s : float
        For connecting and the upgrade, as a whole.

    Raises
    ------
    DeviceError
        The stream cannot be opened (refused, timed out, not a WebSocket).
    """

    def __init__(self, url: str, orchestration: str, *, timeout_s: float = 2.0):
        host, port, path = _split_ws(url)
        self.url = url
        self.orchestration = orchestration
        try:
            self._conn, _ = client_handshake(host, port, path, timeout_s=timeout_s)
            self._conn.send_text(json.dumps({"subscribe_orchestration_events": orchestration}))
        except WebSocketError as err:
            raise DeviceError(
                f"Bridge event stream {url} not available: {err}", transport="bridge"
            ) from err
        self.history: list[BridgeEvent] = []
        self.rejected = 0
        self.error = ""  # why the stream ended, if it did
        self._seq = 0
        self._listeners: list[Callable[[BridgeEvent], Any]] = []
        self._cond = threading.Condition()
        self._closing = False
        self._thread = threading.Thread(target=self._read, daemon=True, name="BridgeEvents")
        self._thread.start()

    @property
    def alive(self) -> bool:
        """Whether the stream is still open."""
        return self._thread.is_alive()

    def _read(self) -> None:
        while not self._closing:
            try:
                opcode, data = self._conn.read_message()  # close() unblocks it
            except WebSocketError as err:
                if not self._closing:
                    self.error = str(err)
                    log.warning("Bridge event stream %s ended: %s", self.url, err)
                break
            if opcode == TEXT:
                self._deliver(data)
        with self._cond:
            self._cond.notify_all()

    def _deliver(self, data: bytes) -> None:
        try:
            event = parse_event(data, self._seq)
        except DeviceError as err:
            self.rejected += 1
            log.debug("dropped a Bridge event: %s", err)
            return
        if event.orchestration != self.orchestration and event.name not in MONITOR_EVENTS:
            return
        with self._cond:
            self._seq += 1
            self.history.append(event)
            del self.history[:-HISTORY]
            listeners = list(self._listeners)
            self._cond.notify_all()
        for listener in listeners:
            try:
                listener(event)
            except Exception:  # a listener's bug must not end the stream
                log.exception("a Bridge event listener failed")

    def subscribe(self, listener: Callable[[BridgeEvent], Any]) -> Callable[[], None]:
        """Call ``listener(event)`` for every later event (on the reader thread).

        Parameters
        ----------
        listener : callable
            Takes a :class:`BridgeEvent`; exceptions are logged, not raised.

        Returns
        -------
        callable
            Call it to unsubscribe.
        """
        with self._cond:
            self._listeners.append(listener)

        def unsubscribe() -> None:
            with self._cond:
                if listener in self._listeners:
                    self._listeners.remove(listener)

        return unsubscribe

    def mark(self) -> int:
        """The sequence number the next event will have (for :meth:`wait_for`).

        Returns
        -------
        int
        """
        with self._cond:
            return self._seq

    def wait_for(
        self, match: Callable[[BridgeEvent], bool], *, after: int = 0, timeout_s: float = 5.0
    ) -> BridgeEvent | None:
        """The first event from ``after`` on that ``match`` accepts.

        Parameters
        ----------
        match : callable
            ``match(event) -> bool``.
        after : int
            Only events with ``seq >= after`` (:meth:`mark` before the call that causes it).
        timeout_s : float
            How long to wait.

        Returns
        -------
        BridgeEvent or None
            None on timeout or when the stream ends.
        """
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                for event in self.history:
                    if event.seq >= after and match(event):
                        return event
                left = deadline - time.monotonic()
                if left <= 0 or not self._thread.is_alive():
                    return None
                self._cond.wait(min(left, 0.25))

    def iterate(self, *, timeout_s: float | None = None) -> Iterator[BridgeEvent]:
        """Events from the call on, as they come.

        Parameters
        ----------
        timeout_s : float, optional
            End when none came for this long (None: only when the stream ends or closes).

        Returns
        -------
        iterator of BridgeEvent
        """
        return self._events_from(self.mark(), 1e9 if timeout_s is None else timeout_s)

    def _events_from(self, seq: int, timeout_s: float) -> Iterator[BridgeEvent]:
        while True:
            event = self.wait_for(lambda e: True, after=seq, timeout_s=timeout_s)
            if event is None:
                return
            seq = event.seq + 1
            yield event

    def close(self) -> None:
        """Close the stream (the reader ends)."""
        self._closing = True
        self._conn.abort()
        self._thread.join(timeout=2)
        self._conn.close()
