"""Looking Glass Bridge client: JSON over HTTP on localhost:33334.

Speaks as Looking Glass's own bridge.js does (docs/looking_glass.md, "Looking Glass
Bridge"): connecting is ``GET /``, ``bridge_version`` (major version 2 or newer) and
``enter_orchestration``; showing a quilt is a *cast*: a playlist with a fresh name
(``instance_playlist``), one entry by file path (``insert_playlist_entry``),
``play_playlist``, then ``delete_playlist`` for the playlist shown before, so a second
cast never collides with the first. ``info()`` uses ``available_output_devices`` and
reads the device nodes the way bridge.js does (``calibration`` and ``defaultQuilt`` as JSON
strings or maps). Every call is ``PUT /<endpoint>`` with a JSON body; a reply succeeds
when its ``status.value`` is ``"Completion"`` or ``"Pending"``; anything else, including a
missing status or an empty body, is a :class:`DeviceError`. Bridge reads the quilt from a
file: arrays are first saved (with their ``_qs`` name) under the cache folder.

Every HTTP exchange (connect, request, the whole reply) is bounded by ``timeout_s`` as a
whole, however slowly the peer trickles its bytes; bytes that are not HTTP are a
:class:`DeviceError`. After ``enter_orchestration`` the client subscribes to Bridge's event
stream (:mod:`hol2lfd_qt.lgp.bridge_events`, ``ws://<host>:9724/event_source`` unless
``events`` names another) and a cast is confirmed by the "New Item Playing" event that names
its playlist; where the stream is not available, casts are not confirmed (``events`` is
None and ``events_error`` says why).
"""

from __future__ import annotations

import http.client
import json
import logging
import secrets
import socket
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.io.png import write_png
from hol2lfd_qt.lgp.bridge_events import BridgeEvent, BridgeEvents, events_url_for
from hol2lfd_qt.lgp.interface import BaseDisplay, DisplayInfo, prepare_quilt
from hol2lfd_qt.lgp.models import recognise
from hol2lfd_qt.lgp.replies import bridge_device, parse_bridge_reply, unwrap
from hol2lfd_qt.paths import cache_dir
from hol2lfd_qt.quilt.io import save_quilt
from hol2lfd_qt.quilt.layout import QuiltLayout
from hol2lfd_qt.quilt.naming import quilt_filename

DEFAULT_ADDRESS = "http://localhost:33334"
__all__ = ["DEFAULT_ADDRESS", "BridgeDisplay", "http_exchange", "unwrap"]
SUCCESS = ("Completion", "Pending")
log = logging.getLogger(__name__)


class _Expired(Exception):
    pass


def http_exchange(
    address: str, method: str, path: str, body: bytes | None, *, timeout_s: float, limit: int
) -> tuple[int, bytes]:
    """One HTTP request and its reply (at most ``limit`` + 1 body bytes) within
    ``timeout_s`` in all: a watchdog closes the socket at the deadline.

    Parameters
    ----------
    address : str
        Base URL (``http://127.0.0.1:33334``).
    method : str
        ``GET`` or ``PUT``.
    path : str
        ``/`` or ``/<endpoint>``.
    body : bytes or None
        JSON body.
    timeout_s : float
        For the whole exchange.
    limit : int
        Body bytes read.

    Returns
    -------
    (int, bytes)
        Status code and body.

    Raises
    ------
    _Expired
        The deadline passed.
    http.client.HTTPException, OSError
        Not HTTP, refused, reset.
    """
    parts = urlsplit(address)
    kind = http.client.HTTPSConnection if parts.scheme == "https" else http.client.HTTPConnection
    conn = kind(parts.hostname or "localhost", parts.port, timeout=timeout_s)
    expired = threading.Event()

    def expire() -> None:
        expired.set()
        sock = conn.sock
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    watchdog = threading.Timer(timeout_s, expire)
    watchdog.daemon = True
    watchdog.start()
    try:
        headers = {"Content-Type": "application/json"} if body is not None else {}
        conn.request(method, parts.path.rstrip("/") + path, body=body, headers=headers)
        reply = conn.getresponse()
        data = reply.read(limit + 1)
        if expired.is_set():
            raise _Expired
        return reply.status, data
    except (http.client.HTTPException, OSError, ValueError):
        if expired.is_set():
            raise _Expired from None
        raise
    finally:
        watchdog.cancel()
        conn.close()


class BridgeDisplay(BaseDisplay):
    """A Looking Glass driven through Looking Glass Bridge.

    Parameters
    ----------
    address : str, optional
        Base URL, default ``http://localhost:33334``.
    timeout_s : float
        Limit of every HTTP exchange (connect, request and the whole reply), of opening
        the event stream, and of the wait for a cast's "New Item Playing", seconds.
    playlist : str
        Stem of the playlist names this client creates (``<stem>_<random>``).
    events : str or bool, optional
        The event stream's address (``ws://HOST:PORT/event_source``); None (default):
        Bridge's own next to ``address`` (port 9724); False: do not subscribe.
    """

    transport = "bridge"

    def __init__(
        self,
        address: str | None = None,
        *,
        timeout_s: float = 5.0,
        playlist: str = "hol2lfd",
        events: str | bool | None = None,
    ):
        self.address = (address or DEFAULT_ADDRESS).rstrip("/")
        self.timeout_s = float(timeout_s)
        self.playlist_stem = playlist
        self.playlist: str | None = None
        self.events: BridgeEvents | None = None
        self.events_error = "not subscribed"
        self.shown: BridgeEvent | None = None
        self._check_address()
        try:
            status, _ = http_exchange(
                self.address, "GET", "/", None, timeout_s=self.timeout_s, limit=1 << 16
            )
        except _Expired as err:
            raise DeviceError(
                f"Looking Glass Bridge at {self.address} timed out: no answer within "
                f"{self.timeout_s:g} s",
                transport="bridge",
            ) from err
        except (http.client.HTTPException, OSError, ValueError) as err:
            raise DeviceError(
                f"Looking Glass Bridge not running at {self.address} ({_reason(err)})",
                transport="bridge",
            ) from err
        if status >= 400:
            raise DeviceError(
                f"Looking Glass Bridge not running at {self.address} (HTTP {status})",
                code=status,
                transport="bridge",
            )
        self.version = self._version()
        reply = self.call("enter_orchestration", {"name": "default"})
        token = unwrap(reply.get("payload"))
        if not isinstance(token, str) or not token:
            token = unwrap(reply.get("orchestration"))
        if not isinstance(token, str) or not token:
            raise DeviceError(
                "enter_orchestration returned no orchestration token", transport="bridge"
            )
        self.orchestration = token
        if events is not False:
            self._subscribe(events if isinstance(events, str) else events_url_for(self.address))

    def _check_address(self) -> None:
        parts = urlsplit(self.address)
        try:
            parts.port  # noqa: B018 (raises on a bad port)
        except ValueError as err:
            raise DeviceError(
                f"Bridge address {self.address!r}: {err}", transport="bridge"
            ) from err
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise DeviceError(
                f"Bridge address {self.address!r}: expected http://HOST[:PORT]", transport="bridge"
            )

    def _subscribe(self, url: str) -> None:
        try:
            self.events = BridgeEvents(url, self.orchestration, timeout_s=min(self.timeout_s, 2.0))
        except DeviceError as err:
            self.events_error = str(err)
            log.info("%s; casts will not be confirmed", err)
        else:
            self.events_error = ""

    def on_event(self, listener: Callable[[BridgeEvent], Any]) -> Callable[[], None] | None:
        """Call ``listener(event)`` for every later Bridge event (on the stream's thread).

        Parameters
        ----------
        listener : callable
            Takes a :class:`~hol2lfd_qt.lgp.bridge_events.BridgeEvent`.

        Returns
        -------
        callable or None
            Unsubscribes; None when there is no event stream (``events_error`` says why).
        """
        return self.events.subscribe(listener) if self.events is not None else None

    def on_display_change(
        self, listener: Callable[[bool, BridgeEvent], Any]
    ) -> Callable[[], None] | None:
        """Call ``listener(connected, event)`` when a display is plugged in (True) or out
        (False): Bridge's Monitor Connect / Disconnect.

        Parameters
        ----------
        listener : callable
            ``listener(connected: bool, event: BridgeEvent)``, on the stream's thread.

        Returns
        -------
        callable or None
            Unsubscribes; None when there is no event stream.
        """

        def monitor(event: BridgeEvent) -> None:
            if event.name in ("Monitor Connect", "Monitor Disconnect"):
                listener(event.name == "Monitor Connect", event)

        return self.on_event(monitor)

    def _version(self) -> str:
        """``bridge_version``: bridge.js treats major 0 or an unparsable answer as no Bridge."""
        value = unwrap(self.call("bridge_version", {}).get("payload"))
        parts = str(value).split(".")
        if not parts[0].isdigit() or int(parts[0]) < 2:
            raise DeviceError(
                f"Bridge version {str(value)[:40]!r} is too old or unreadable (2.x needed)",
                transport="bridge",
            )
        return str(value)

    def call(self, endpoint: str, body: dict) -> dict:
        """``PUT /<endpoint>`` with a JSON body; return the decoded reply or raise.

        Parameters
        ----------
        endpoint : str
            Bridge endpoint (``enter_orchestration``, ``insert_playlist_entry``, ...).
        body : dict
            JSON body.

        Returns
        -------
        dict
            The decoded reply (typed nodes kept; see :func:`unwrap`).

        Raises
        ------
        DeviceError
            HTTP error, timeout (``timeout_s`` for the whole exchange), refused connection,
            an answer that is not HTTP, empty / non-JSON / too deep / too large body, or a
            status other than Completion / Pending.
        """
        data = json.dumps(body).encode("utf-8")
        try:
            code, raw = http_exchange(
                self.address,
                "PUT",
                f"/{endpoint}",
                data,
                timeout_s=self.timeout_s,
                limit=parse_bridge_reply.max_bytes,
            )
        except _Expired as err:
            raise DeviceError(
                f"Bridge '{endpoint}' timed out after {self.timeout_s:g} s", transport="bridge"
            ) from err
        except (http.client.HTTPException, OSError, ValueError) as err:
            raise DeviceError(
                f"Bridge '{endpoint}' failed: {_reason(err)}", transport="bridge"
            ) from err
        if code >= 400:
            raise DeviceError(
                f"Bridge '{endpoint}' failed: HTTP {code}", code=code, transport="bridge"
            )
        reply = parse_bridge_reply(raw, endpoint)
        status = unwrap(reply.get("status"))
        if status not in SUCCESS:
            raise DeviceError(
                f"Bridge '{endpoint}' failed with status {str(status)[:60]!r}", transport="bridge"
            )
        return reply

    def info(self) -> DisplayInfo:
        """The first Looking Glass Bridge lists (a node whose hwid contains "LKG").

        Returns
        -------
        DisplayInfo
            Calibration, default quilt (the device's, else its model's) and recognised model.
        """

        reply = self.call("available_output_devices", {"orchestration": self.orchestration})
        device = bridge_device(unwrap(reply.get("payload")))
        model = recognise(device.calibration, device.hwid)
        return DisplayInfo(
            transport="bridge",
            name=device.hardware_version,
            calibration=device.calibration,
            hwid=device.hwid,
            index=device.index,
            state=device.state,
            address=self.address,
            version=self.version,
            default_layout=device.default_layout or (model.quilt if model else None),
            model=model.key if model else "",
            extra={"windowCoords": device.window_coords},
        )

    def _quilt_file(
        self, quilt, layout: QuiltLayout | None, encoding: str = "png"
    ) -> tuple[Path, QuiltLayout]:
        prepared = prepare_quilt(quilt, layout, need_bytes=False)
        if prepared.path is not None:
            return prepared.path.resolve(), prepared.layout

        path = Path(cache_dir()) / "bridge" / quilt_filename("hol2lfd", prepared.layout)
        if encoding == "png":
            save_quilt(path, prepared.array, prepared.layout, {"sent_to": "bridge"})
        elif encoding in ("libdeflate-1", "stored"):  # fast: no metadata, Bridge gets the call's
            write_png(path, np.ascontiguousarray(prepared.array), compress=encoding)
        else:
            raise DeviceError(
                f"Bridge quilt encoding must be png, libdeflate-1 or stored, got {encoding!r}",
                transport="bridge",
            )
        return path.resolve(), prepared.layout

    def show(
        self,
        quilt,
        layout: QuiltLayout | None = None,
        *,
        confirm: bool = True,
        progress: Callable[[float], Any] | None = None,
        encoding: str = "png",
    ) -> dict:
        """Cast one quilt: a fresh one-entry playlist, play it, delete the previous one.

        Returns
        -------
        dict
            The ``play_playlist`` reply.

        Parameters
        ----------
        quilt : str, Path or numpy.ndarray
            A quilt file (Bridge reads it by path), or an array saved under the cache first.
        layout : QuiltLayout, optional
            Needed for an array without a ``_qs`` name.
        confirm : bool
            With the event stream: wait (up to ``timeout_s``) for Bridge's "New Item
            Playing" naming this cast's playlist (then kept in ``shown``).
        progress : callable, optional
            ``progress(fraction)`` for Bridge's Progress events while it loads the quilt.
        encoding : {"png", "libdeflate-1", "stored"}
            How an array is written for Bridge: ``png`` (default) a full quilt file with
            its metadata; the others a fast PNG without metadata (the live mode's).

        Raises
        ------
        DeviceError
            A call failed, or (``confirm``) Bridge did not report the cast playing in time.
        """
        path, lay = self._quilt_file(quilt, layout, encoding)
        after = self.events.mark() if self.events is not None else 0
        unsubscribe = None
        if progress is not None and self.events is not None:

            def loading(event: BridgeEvent) -> None:
                if event.name.startswith("Progress") and event.progress is not None:
                    progress(event.progress)

            unsubscribe = self.events.subscribe(loading)
        try:
            reply = self._cast(path, lay)
            if confirm and self.events is not None:
                self._confirm(self.playlist, after)
        finally:
            if unsubscribe is not None:
                unsubscribe()
        return reply

    def _confirm(self, name: str, after: int) -> None:
        """Wait for "New Item Playing" naming ``name``. A stream that reported nothing of
        this orchestration during the cast (within a second) is not this Bridge's (another
        one on port 9724, or one that does not report): the cast stays unconfirmed."""
        mine = self.events.wait_for(
            lambda e: e.orchestration == self.orchestration and e.name.startswith("Playlist"),
            after=after,
            timeout_s=min(1.0, self.timeout_s),
        )
        if mine is None:
            self.shown = None
            self.events_error = f"the event stream {self.events.url} reported nothing of this cast"
            return
        self.shown = self.events.wait_for(
            lambda e: e.name == "New Item Playing" and e.fields.get("playlist_name") == name,
            after=after,
            timeout_s=self.timeout_s,
        )
        if self.shown is None:
            why = f" (the event stream ended: {self.events.error})" if self.events.error else ""
            raise DeviceError(
                f"Bridge accepted the quilt but reported no 'New Item Playing' for playlist "
                f"{name} within {self.timeout_s:g} s{why}",
                transport="bridge",
            )

    def _cast(self, path: Path, lay: QuiltLayout) -> dict:
        orch = self.orchestration
        name = f"{self.playlist_stem}_{secrets.token_hex(4)}"
        self.call("instance_playlist", {"orchestration": orch, "name": name, "loop": True})
        entry = {
            "orchestration": orch,
            "id": 0,
            "name": name,
            "index": 0,
            "uri": str(path),
            "rows": lay.rows,
            "cols": lay.cols,
            "focus": 0,
            "aspect": lay.aspect,
            "view_count": lay.n_views,
            "isRGBD": 0,
            "tag": "",
            # documented by the Bridge API beyond what bridge.js sends
            "zoom": 1,
            "crop_pos_x": 0,
            "crop_pos_y": 0,
            "durationMS": 60000,
        }
        self.call("insert_playlist_entry", entry)
        reply = self.call("play_playlist", {"orchestration": orch, "name": name, "head_index": -1})
        previous, self.playlist = self.playlist, name
        if previous is not None:
            self._delete(previous)
        return reply

    def _delete(self, name: str) -> None:
        self.call(
            "delete_playlist", {"orchestration": self.orchestration, "name": name, "loop": True}
        )

    def hide(self) -> None:
        """Stop showing our quilt (deletes our playlist)."""
        if self.playlist is not None:
            name, self.playlist = self.playlist, None
            self._delete(name)

    def close(self) -> None:
        """Close the event stream and leave the orchestration (``exit_orchestration``, as
        bridge.js's disconnect); a Bridge that no longer answers is logged, not raised."""
        if self.events is not None:
            self.events.close()
        try:
            self.call("exit_orchestration", {"orchestration": self.orchestration})
        except DeviceError as err:
            log.warning("leaving the Bridge orchestration failed: %s", err)


def _reason(err: BaseException) -> str:
    """What went wrong, in words (an answer that is not HTTP says so)."""
    if isinstance(err, http.client.BadStatusLine | http.client.LineTooLong):
        return f"the answer is not HTTP ({type(err).__name__})"
    if isinstance(err, http.client.HTTPException):
        return f"broken HTTP answer ({type(err).__name__}: {str(err)[:60]})"
    text = str(err) or type(err).__name__
    return text[:120]
