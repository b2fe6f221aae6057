"""A Looking Glass Bridge stand-in: HTTP on loopback (docs/looking_glass.md,
"The mock device").

:class:`MockBridge` serves every call Looking Glass's own bridge.js makes for connect
(``GET /``, ``bridge_version``, ``api_version``, ``enter_orchestration``,
``exit_orchestration``), ``getDisplays`` (``available_output_devices``, with device nodes
shaped as bridge.js reads them: ``calibration`` and ``defaultQuilt`` as JSON strings,
``hardwareVersion``, ``hwid``, ``index``, ``state``, ``windowCoords``), ``cast``
(``instance_playlist``, ``insert_playlist_entry``, ``play_playlist``,
``delete_playlist``), ``showWindow`` (``show_window``) and the transport controls
(``transport_control_play|pause|next|previous|seek_to_index``, ``update_current_entry``).
Values may come as numbers or as strings. Every call is recorded in ``.calls``.

Bridge's event stream is served too (:mod:`hol2lfd_qt.lgp.mock.events`, its own port):
the calls emit the events Bridge emits for them (Playlist Instance / Insert / Delete;
Sync/Play Playlist, Progress Start / Update / Completion while the quilt loads, New Item
Playing, Sync/Play Playlist Complete; Transport Control Play / Pause / Next / Previous),
and :meth:`MockBridge.plug` / :meth:`MockBridge.unplug` a display emit Monitor Connect /
Disconnect. Events leave from one thread, in the order of the calls.
"""

from __future__ import annotations

import json
import queue
import secrets
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.mock.events import EventSource
from hol2lfd_qt.lgp.models import get_model

#: Largest request body the mock reads (bytes).
MAX_BODY = 1 << 20


def _node(name: str, value: Any, kind: str = "WSTRING") -> dict:
    return {"name": name, "type": kind, "value": value}


def _int(value: Any) -> int | None:
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return int(number) if number == number and abs(number) < 1e9 and number == int(number) else None


class MockBridge:
    """Looking Glass Bridge stand-in: HTTP on 127.0.0.1 (free port), in a thread.

    Parameters
    ----------
    model : str, optional
        Catalogue key; its template calibration, default quilt and hardware version.
        Default: a real Portrait's calibration.
    calibration : Calibration, optional
        Overrides the model's.
    no_device : bool
        Report no display (and fail ``play_playlist``).
    version : str
        What ``bridge_version`` answers (bridge.js needs 2.2 or newer for show_window).
    port : int
        Port on 127.0.0.1; 0 (default) picks a free one. (Bridge itself uses 33334.)
    events : bool
        Serve the event stream (default True); without it bridge.js disconnects itself.
    events_port : int
        Port of the event stream on 127.0.0.1; 0 (default) a free one (Bridge's is 9724).

    Notes
    -----
    ``fail = {"endpoint": "Failure" | "empty" | "http500"}`` makes one endpoint fail with
    that status, an empty body or an HTTP error. State: ``playlists`` (name → entries),
    ``playing``, ``window_shown``, ``transport`` (the transport calls in order).
    ``silence`` holds event names not to emit (a Bridge that never confirms).
    """

    def __init__(
        self,
        *,
        model: str | None = None,
        calibration: Calibration | None = None,
        no_device: bool = False,
        version: str = "2.4.10",
        port: int = 0,
        events: bool = True,
        events_port: int = 0,
    ):
        self.model = get_model(model or "portrait")
        default = Calibration.portrait_mock() if model is None else self.model.calibration
        self.calibration = calibration or default
        self.no_device = no_device
        self.version = version
        self.port = int(port)
        self.calls: list[tuple[str, Any]] = []
        self.fail: dict[str, str] = {}
        self.playlists: dict[str, list[dict]] = {}
        self.deleted: list[str] = []
        self.playing: str | None = None
        self.playing_index = 0
        self.window_shown: bool | None = None
        self.transport: list[str] = []
        self.token = "orch-" + secrets.token_hex(4)
        self.events = EventSource(events_port) if events else None
        self.silence: set[str] = set()  # event names not to emit (tests)
        self._emits: queue.Queue = queue.Queue()
        self._emitter: threading.Thread | None = None
        self._server: ThreadingHTTPServer | None = None
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self.address = ""

    def start(self) -> MockBridge:
        """Listen on 127.0.0.1 (``port``, 0 for a free one) and serve from a thread.

        Returns
        -------
        MockBridge
            ``self``.

        Raises
        ------
        DeviceError
            If a port is taken, or out of range.
        """
        for port in (self.port, self.events.port if self.events else 0):
            if not 0 <= port <= 65535:
                raise DeviceError(
                    f"mock Bridge port {port} is out of range (0..65535; 0 picks a free one)",
                    transport="bridge",
                )
        try:
            self._server = ThreadingHTTPServer(("127.0.0.1", self.port), _handler_for(self))
        except OSError as err:
            raise DeviceError(
                f"mock Bridge cannot listen on 127.0.0.1:{self.port}: {err}", transport="bridge"
            ) from err
        if self.events is not None:
            try:
                self.events.start()
            except DeviceError:
                self._server.server_close()
                self._server = None
                raise
            self._emitter = threading.Thread(target=self._emit_loop, daemon=True)
            self._emitter.start()
        self._server.daemon_threads = True
        self.address = f"http://127.0.0.1:{self._server.server_address[1]}"
        self._thread = threading.Thread(
            target=self._server.serve_forever,
            kwargs={"poll_interval": 0.05},
            daemon=True,
            name="MockBridge",
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving and close the sockets."""
        if self._emitter is not None:
            self._emits.put(None)
            self._emitter.join(timeout=5)
            self._emitter = None
        if self.events is not None:
            self.events.stop()
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None

    def __enter__(self) -> MockBridge:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def events_address(self) -> str:
        """``ws://127.0.0.1:<port>/event_source`` ("" without the event stream)."""
        return self.events.address if self.events is not None else ""

    def emit(self, event: str, message: str = "", *, monitor: bool = False, **fields) -> None:
        """Queue one event (sent in order from the emitter thread; none without events).

        Parameters
        ----------
        event : str
            Its name ("New Item Playing").
        message : str
            Its ``message`` field.
        monitor : bool
            A monitor event (to every subscriber, orchestration "").
        **fields
            Its other fields (typed as Bridge types them).
        """
        if self.events is not None and event not in self.silence:
            self._emits.put((event, "" if monitor else self.token, message, fields))

    def _emit_loop(self) -> None:
        while (item := self._emits.get()) is not None:
            event, orchestration, message, fields = item
            self.events.emit(event, orchestration, message, **fields)

    def plug(self) -> None:
        """A display appears: report it, and emit Monitor Connect."""
        self.no_device = False
        cal = self.calibration
        self.emit(
            "Monitor Connect",
            f"{self.model.name} connected",
            monitor=True,
            head_index=0,
            width=cal.screen_w,
            height=cal.screen_h,
            x=1920,
            y=0,
            hw=self.model.hardware_version,
            hw_long_name=self.model.name,
            hw_short_name=self.model.key,
            name=cal.hwid,
            made_by_looking_glass="true",
        )

    def unplug(self) -> None:
        """The display goes: report none, and emit Monitor Disconnect."""
        self.no_device = True
        self.emit(
            "Monitor Disconnect",
            f"{self.model.name} disconnected",
            monitor=True,
            head_index=0,
            name=self.calibration.hwid,
        )

    @property
    def endpoints(self) -> list[str]:
        """The endpoints called, in order."""
        return [name for name, _ in self.calls]

    def _status(self, value: str, payload: Any = None) -> dict:
        return {
            "name": "value",
            "orchestration": _node("orchestration", self.token),
            "payload": payload if payload is not None else _node("payload", ""),
            "status": _node("status", value),
        }

    def device_nodes(self) -> dict:
        """``payload.value`` of ``available_output_devices``: typed nodes keyed by index.

        Returns
        -------
        dict
            ``{"0": node}`` for the mocked model (``{}`` with ``no_device``): calibration and
            defaultQuilt as JSON strings, hardwareVersion, hwid, index, state, windowCoords.
        """
        if self.no_device:
            return {}
        lay = self.model.reported_quilt
        quilt = {
            "quiltAspect": lay.aspect,
            "quiltX": lay.width,
            "quiltY": lay.height,
            "tileX": lay.cols,
            "tileY": lay.rows,
        }
        device = {
            "calibration": _node("calibration", json.dumps(self.calibration.to_visual_json())),
            "defaultQuilt": _node("defaultQuilt", json.dumps(quilt)),
            "hardwareVersion": _node("hardwareVersion", self.model.hardware_version),
            "hwid": _node("hwid", self.calibration.hwid),
            "index": _node("index", 0, "UNSIGNED_INT"),
            "state": _node("state", "ok"),
            "windowCoords": _node(
                "windowCoords",
                {"x": _node("x", 1920, "INT"), "y": _node("y", 0, "INT")},
                "VARIANT_MAP",
            ),
        }
        return {"0": _node("0", device, "VARIANT_MAP")}

    def handle(self, endpoint: str, body: Any) -> dict | None:
        """The reply to one call (``None``: an empty body).

        Parameters
        ----------
        endpoint : str
            The path called (without the slash).
        body : object
            The decoded JSON body.

        Returns
        -------
        dict or None
            The reply (typed nodes as Bridge sends them).
        """
        mode = self.fail.get(endpoint)
        if mode == "empty":
            return None
        if mode:
            return self._status(mode)
        if not isinstance(body, dict):
            return self._status("UnknownError")
        if endpoint in ("bridge_version", "api_version"):
            return self._status("Completion", _node("value", self.version))
        if endpoint == "enter_orchestration":
            return self._status("Completion", _node("value", self.token))
        if body.get("orchestration") != self.token:
            return self._status("InvalidOrchestration")
        with self._lock:
            return self._handle_orchestrated(endpoint, body)

    def _handle_orchestrated(self, endpoint: str, body: dict) -> dict:
        name = str(body.get("name"))
        if endpoint == "exit_orchestration":
            return self._status("Completion")
        if endpoint == "available_output_devices":
            return self._status("Completion", _node("value", self.device_nodes(), "VARIANT_MAP"))
        if endpoint == "instance_playlist":
            self.playlists[name] = []
            self.emit("Playlist Instance", name=name)
            return self._status("Completion")
        if endpoint == "insert_playlist_entry":
            return self._insert(body)
        if endpoint == "play_playlist":
            if name not in self.playlists or not self.playlists[name] or self.no_device:
                return self._status("Failure")
            self.playing, self.playing_index = name, 0
            self._play_events(name)
            return self._status("Pending")
        if endpoint == "delete_playlist":
            if self.playlists.pop(name, None) is None:
                return self._status("UnknownPlaylist")
            self.deleted.append(name)
            self.emit("Playlist Delete", name=name)
            if self.playing == name:
                self.playing = None
            return self._status("Completion")
        if endpoint == "show_window":
            self.window_shown = str(body.get("show_window")).lower() in ("true", "1")
            return self._status("Completion")
        if endpoint.startswith("transport_control_") or endpoint == "update_current_entry":
            if self.playing is None:
                return self._status("Failure")
            self.transport.append(endpoint)
            self._transport_events(endpoint)
            return self._status("Completion")
        return self._status("UnknownEndpoint")

    def _play_events(self, name: str) -> None:
        """What Bridge emits while it plays a playlist: it loads the entry's quilt
        (progress: one update per MiB of the file, 1..10), then plays it."""
        entry = self.playlists[name][self.playing_index]
        self.emit("Sync/Play Playlist", name=name)
        try:
            size = Path(str(entry.get("uri"))).stat().st_size
        except OSError:
            size = 0
        steps = min(max(size >> 20, 1), 10)
        self.emit("Progress Start", progress_type="Loading quilt", progress=0.0)
        for step in range(1, steps + 1):
            self.emit("Progress Update", progress_type="Loading quilt", progress=step / steps)
        self.emit("Progress Completion", progress_type="Loading quilt", progress=1.0)
        self._new_item(name)
        self.emit("Sync/Play Playlist Complete", name=name)

    def _new_item(self, name: str) -> None:
        entry = self.playlists[name][self.playing_index]
        self.emit(
            "New Item Playing",
            f"playing {entry.get('uri')}",
            index=self.playing_index,
            playlist_name=name,
            tag=str(entry.get("tag", "")),
        )

    def _transport_events(self, endpoint: str) -> None:
        verb = endpoint.removeprefix("transport_control_")
        if verb not in ("play", "pause", "next", "previous"):
            return
        self.emit(f"Transport Control {verb.capitalize()}", name=self.playing)
        entries = self.playlists.get(self.playing) or []
        if verb in ("next", "previous") and entries:
            step = 1 if verb == "next" else -1
            self.playing_index = (self.playing_index + step) % len(entries)
            self._new_item(self.playing)

    def _insert(self, body: dict) -> dict:
        entries = self.playlists.get(str(body.get("name")))
        if entries is None:
            return self._status("UnknownPlaylist")
        rows, cols, count = (
            _int(body.get("rows")),
            _int(body.get("cols")),
            _int(body.get("view_count")),
        )
        try:
            aspect = float(body.get("aspect"))
        except (TypeError, ValueError):
            return self._status("BadParameters")
        if None in (rows, cols, count) or not (1 <= rows <= 50 and 1 <= cols <= 50):
            return self._status("BadParameters")
        if rows * cols != count or not 0.1 <= aspect <= 10:
            return self._status("BadParameters")
        if not Path(str(body.get("uri", ""))).is_file():
            return self._status("BadParameters")
        entries.append(dict(body))
        self.emit("Playlist Insert", index=len(entries) - 1, uri=str(body.get("uri")))
        return self._status("Completion")


def _handler_for(bridge: MockBridge) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args) -> None:  # keep test output quiet
            pass

        def _reply(self, status: int, body: bytes) -> None:
            self.send_response(status)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self) -> None:  # noqa: N802 (http.server API)
            if self.path in ("", "/"):
                self._reply(200, b'{"name": "Looking Glass Bridge (mock)"}')
            else:
                self._reply(404, b"")

        def _call(self) -> None:
            length = min(int(self.headers.get("Content-Length") or 0), MAX_BODY)
            raw = self.rfile.read(length) if length else b""
            endpoint = self.path.strip("/")
            try:
                body = json.loads(raw) if raw else {}
            except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
                body = None
            bridge.calls.append((endpoint, body))
            if bridge.fail.get(endpoint) == "http500":
                self._reply(500, b"")
                return
            reply = bridge.handle(endpoint, body)
            self._reply(200, b"" if reply is None else json.dumps(reply).encode())

        do_PUT = _call  # noqa: N815
        do_POST = _call  # noqa: N815

    return Handler
