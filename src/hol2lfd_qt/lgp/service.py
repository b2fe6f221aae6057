"""HoloPlay Service client: CBOR messages over NNG request/reply.

Every request is the CBOR map ``{"cmd": {<verb>: {...}}, "bin": <bytes>}``; every reply a
CBOR map with an integer ``error`` (0 = ok; see :data:`ERROR_CODES`). Addresses:

- ``ipc:///tmp/holoplay-driver.ipc`` (default) or any NNG address (``tcp://…``), dialled
  with a pynng ``Req0`` socket;
- ``ws://localhost:11222/driver``: also dialled with pynng (NNG's websocket transport),
  or, with ``ws_client="raw"``, by a small built-in websocket client that does the framing
  itself (subprotocol ``rep.sp.nanomsg.org``; each message prefixed with a 4-byte
  big-endian request id whose high bit is set, echoed in the reply).

Client-side failures (no service, timeout, message too big, broken connection) are
:class:`DeviceError` with ``code=None``; an error code in a reply is a ``DeviceError`` with
that ``code`` and its meaning in the message.
"""

from __future__ import annotations

import base64
import hashlib
import os
import secrets
import socket
import struct
import time
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

from hol2lfd_qt.errors import DeviceError
from hol2lfd_qt.lgp.addresses import address_problem
from hol2lfd_qt.lgp.interface import BaseDisplay, DisplayInfo, prepare_quilt
from hol2lfd_qt.lgp.models import recognise
from hol2lfd_qt.lgp.probe import probe_peer
from hol2lfd_qt.lgp.replies import ERROR_CODES, decode_reply, pick_service_device
from hol2lfd_qt.quilt.layout import QuiltLayout

DEFAULT_ADDRESS = "ipc:///tmp/holoplay-driver.ipc"
DEFAULT_WS_ADDRESS = "ws://localhost:11222/driver"
WS_SUBPROTOCOL = "rep.sp.nanomsg.org"
__all__ = ["DEFAULT_ADDRESS", "ERROR_CODES", "ServiceDisplay", "decode_reply", "encode_request"]


def encode_request(verb: str, args: dict | None = None, bin: bytes | None = None) -> bytes:
    """CBOR bytes of ``{"cmd": {verb: args}, "bin": bin}``, as holoplay-core encodes them.

    Parameters
    ----------
    verb : str
        ``init``, ``info``, ``show``, ``wipe``, ``hide``, ``cache``, ``check``, ``delete``.
    args : dict, optional
        The verb's map.
    bin : bytes, optional
        Image file bytes; verbs without data send ``null`` (holoplay-core's
        ``bin: null``), see docs/looking_glass.md, "What the vendor's clients send".

    Returns
    -------
    bytes
    """
    import cbor2

    data = bytes(bin) if bin else None
    return cbor2.dumps({"cmd": {verb: dict(args or {})}, "bin": data})


def _xor_mask(data: np.ndarray, mask: bytes) -> np.ndarray:
    """RFC 6455 masking: byte i XOR mask[i % 4]."""
    key = np.frombuffer(mask, dtype=np.uint8)
    return data ^ np.tile(key, -(-len(data) // 4))[: len(data)]


class _RawWebSocket:
    """Minimal RFC 6455 client for the service's websocket endpoint (binary messages)."""

    _GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"

    def __init__(self, url: str, *, timeout_s: float):
        parts = urlsplit(url)
        if parts.scheme != "ws" or not parts.hostname:
            raise DeviceError(f"not a ws:// address: {url}", transport="service")
        self.url = url
        self.timeout_s = timeout_s
        port = parts.port or 80
        path = parts.path or "/"
        try:
            self.sock = socket.create_connection((parts.hostname, port), timeout=timeout_s)
        except ConnectionRefusedError as err:
            raise DeviceError(
                f"HoloPlay Service not running: nothing listens at {url}", transport="service"
            ) from err
        except TimeoutError as err:
            raise DeviceError(f"timed out connecting to {url}", transport="service") from err
        except OSError as err:
            raise DeviceError(f"cannot connect to {url}: {err}", transport="service") from err
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET {path} HTTP/1.1\r\nHost: {parts.hostname}:{port}\r\n"
            "Upgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
            f"Sec-WebSocket-Protocol: {WS_SUBPROTOCOL}\r\n\r\n"
        )
        self.sock.sendall(request.encode("ascii"))
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self._recv_some(4096)
            head += chunk
        head, self._buffer = head.split(b"\r\n\r\n", 1)
        lines = head.decode("latin-1").split("\r\n")
        if not lines[0].startswith("HTTP/1.1 101"):
            self.close()
            raise DeviceError(
                f"websocket handshake with {url} refused: {lines[0]}", transport="service"
            )
        headers = {
            k.strip().lower(): v.strip() for k, _, v in (line.partition(":") for line in lines[1:])
        }
        accept = base64.b64encode(hashlib.sha1((key + self._GUID).encode()).digest()).decode()
        if headers.get("sec-websocket-accept") != accept:
            self.close()
            raise DeviceError(
                f"websocket handshake with {url}: bad accept key", transport="service"
            )

    def _recv_some(self, n: int) -> bytes:
        try:
            chunk = self.sock.recv(n)
        except TimeoutError as err:
            raise DeviceError(
                f"no reply from HoloPlay Service at {self.url} within {self.timeout_s:g} s",
                transport="service",
            ) from err
        except OSError as err:
            raise DeviceError(
                f"connection to {self.url} broken: {err}", transport="service"
            ) from err
        if not chunk:
            raise DeviceError(
                f"connection to {self.url} closed by the service", transport="service"
            )
        return chunk

    def _read_exact(self, n: int) -> bytes:
        while len(self._buffer) < n:
            self._buffer += self._recv_some(max(65536, n - len(self._buffer)))
        data, self._buffer = self._buffer[:n], self._buffer[n:]
        return data

    #: Largest frame sent; NNG's websocket listener refuses big single frames, so long
    #: messages (quilts) go out as a fragmented message.
    MAX_FRAME = 1 << 16

    def _send_frame(self, opcode: int, payload: bytes, *, fin: bool = True) -> None:
        n = len(payload)
        head = bytes([(0x80 if fin else 0) | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        data = np.frombuffer(payload, dtype=np.uint8)
        try:
            self.sock.sendall(head + mask + _xor_mask(data, mask).tobytes())
        except OSError as err:
            raise DeviceError(f"sending to {self.url} failed: {err}", transport="service") from err

    def _send_message(self, payload: bytes) -> None:
        """Send one binary message, fragmented into frames of at most MAX_FRAME bytes."""
        view = memoryview(payload)
        step = self.MAX_FRAME
        starts = range(0, max(len(payload), 1), step)
        for i, start in enumerate(starts):
            last = start + step >= len(payload)
            self._send_frame(0x2 if i == 0 else 0x0, bytes(view[start : start + step]), fin=last)

    def _recv_message(self) -> bytes:
        parts = []
        while True:
            b0, b1 = self._read_exact(2)
            opcode, fin = b0 & 0x0F, b0 & 0x80
            n = b1 & 0x7F
            if n == 126:
                (n,) = struct.unpack(">H", self._read_exact(2))
            elif n == 127:
                (n,) = struct.unpack(">Q", self._read_exact(8))
            mask = self._read_exact(4) if b1 & 0x80 else None
            payload = self._read_exact(n)
            if mask:
                payload = _xor_mask(np.frombuffer(payload, np.uint8), mask).tobytes()
            if opcode == 0x8:
                raise DeviceError(f"{self.url} closed the websocket", transport="service")
            if opcode == 0x9:
                self._send_frame(0xA, payload)
                continue
            if opcode == 0xA:
                continue
            parts.append(payload)
            if fin:
                return b"".join(parts)

    def request(self, body: bytes) -> bytes:
        request_id = secrets.randbits(31) | 0x80000000
        self._send_message(struct.pack(">I", request_id) + body)
        deadline = time.monotonic() + self.timeout_s
        while True:
            message = self._recv_message()
            if len(message) >= 4 and struct.unpack(">I", message[:4])[0] == request_id:
                return message[4:]
            if time.monotonic() > deadline:  # only stale replies arrived
                raise DeviceError(
                    f"no reply from HoloPlay Service at {self.url} within {self.timeout_s:g} s",
                    transport="service",
                )

    def close(self) -> None:
        """Close politely: a short pause, a close frame, the peer's close frame, then the
        TCP socket. NNG's websocket server (nng 1.x, see nanomsg/nng#2110) can crash when
        a peer disconnects while it is still completing its last reply; the pause (25 ms)
        lets it finish first."""
        time.sleep(0.025)
        try:
            self._send_frame(0x8, struct.pack(">H", 1000))
            self.sock.settimeout(min(self.timeout_s, 1.0))
            deadline = time.monotonic() + min(self.timeout_s, 1.0)
            while time.monotonic() < deadline:
                b0, b1 = self._read_exact(2)
                n = b1 & 0x7F
                if n == 126:
                    (n,) = struct.unpack(">H", self._read_exact(2))
                elif n == 127:
                    (n,) = struct.unpack(">Q", self._read_exact(8))
                self._read_exact(n + (4 if b1 & 0x80 else 0))
                if b0 & 0x0F == 0x8:
                    break
        except (DeviceError, OSError):
            pass
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        try:
            self.sock.close()
        except OSError:
            pass


class ServiceDisplay(BaseDisplay):
    """A Looking Glass driven through HoloPlay Service.

    Parameters
    ----------
    address : str, optional
        NNG address of the service; default :data:`DEFAULT_ADDRESS`.
    timeout_s : float
        Limit for connecting and for every reply (and send), seconds.
    appid : str
        Sent in ``init``.
    onclose : {"none", "wipe", "hide"}
        What the service does with our quilt when we disconnect.
    ws_client : {"nng", "raw"}
        For ``ws://`` addresses: pynng's websocket transport or the built-in client.
    target_display : int, optional
        Device index for ``show``/``wipe``; default the first calibrated device.

    Examples
    --------
    >>> with ServiceDisplay("ipc:///tmp/holoplay-driver.ipc") as lkg:   # doctest: +SKIP
    ...     print(lkg.info().calibration)
    ...     lkg.show("dices4k_qs8x6a0.75.png")
    """

    transport = "service"

    def __init__(
        self,
        address: str | None = None,
        *,
        timeout_s: float = 5.0,
        appid: str = "hol2lfd_qt",
        onclose: str = "none",
        ws_client: str = "nng",
        target_display: int | None = None,
    ):
        self.address = address or DEFAULT_ADDRESS
        self.timeout_s = float(timeout_s)
        self.target_display = target_display
        self._sock = None
        self._raw = None
        self._lost = False
        if ws_client not in ("nng", "raw"):
            raise DeviceError(
                f"ws_client must be 'nng' or 'raw', got {ws_client!r}", transport="service"
            )
        problem = address_problem(self.address)
        if problem:
            raise DeviceError(
                f"HoloPlay Service address {self.address!r:.80}: {problem}", transport="service"
            )
        if ws_client == "raw" and self.address.startswith("ws://"):
            self._raw = _RawWebSocket(self.address, timeout_s=self.timeout_s)
        else:
            self._connect_nng()
        try:
            self.init_reply = self.request("init", {"appid": appid, "onclose": onclose})
        except BaseException:
            self.close()
            raise

    def _not_running(self, err: Exception | None = None) -> DeviceError:
        hint = ""
        if self.address.startswith("ipc://"):
            path = self.address[len("ipc://") :]
            hint = " (no socket file)" if not Path(path).exists() else ""
        return DeviceError(
            f"HoloPlay Service not running: nothing listens at {self.address}{hint}",
            transport="service",
        )

    def _probe_tcp(self, deadline: float) -> None:
        """For tcp:// and ws:// addresses: :func:`hol2lfd_qt.lgp.probe.probe_peer`."""

        probe_peer(self.address, deadline, self.timeout_s, self._not_running, self._silent)

    def _silent(self) -> DeviceError:
        return DeviceError(
            f"HoloPlay Service at {self.address} did not complete the connection "
            f"within {self.timeout_s:g} s (something listens there but does not "
            "speak the service's protocol)",
            transport="service",
        )

    def _connect_nng(self) -> None:
        """Dial without blocking and wait for a connected pipe up to ``timeout_s`` (a peer
        that accepts TCP but never completes NNG's handshake fails at the timeout)."""
        import pynng

        if self.address.startswith("ipc://") and not Path(self.address[6:]).exists():
            raise self._not_running()
        deadline = time.monotonic() + self.timeout_s
        self._probe_tcp(deadline)
        ms = max(1, int(round(self.timeout_s * 1000)))
        sock = pynng.Req0(recv_timeout=ms, send_timeout=ms)
        sock.recv_max_size = 0
        sock.add_post_pipe_remove_cb(self._pipe_removed)
        try:
            sock.dial(self.address, block=False)
        except pynng.NNGException as err:
            sock.close()
            raise DeviceError(
                f"cannot connect to HoloPlay Service at {self.address}: {err}", transport="service"
            ) from err
        while not sock.pipes:
            if time.monotonic() > deadline:
                sock.close()
                raise self._silent()
            time.sleep(0.005)
        self._sock = sock

    def _pipe_removed(self, pipe) -> None:
        self._lost = True

    # ---- protocol ----
    def request(self, verb: str, args: dict | None = None, bin: bytes | None = None) -> dict:
        """Send one command, wait for its reply (``timeout_s``), return the decoded reply.

        Parameters
        ----------
        verb : str
            ``init``, ``info``, ``show``, ``wipe``, ``hide``, ``cache``, ``check``, ``delete``.
        args : dict, optional
            The verb's map.
        bin : bytes, optional
            Image file bytes; ``None`` sends ``bin: null``.

        Returns
        -------
        dict
            The decoded reply (``error`` 0).

        Raises
        ------
        DeviceError
            ``code`` set for an error in the reply; ``code=None`` for client-side
            failures (not connected, timeout, connection lost, message too big).
        """
        body = encode_request(verb, args, bin)
        if self._raw is not None:
            return decode_reply(self._raw.request(body), verb=verb)
        if self._sock is None:
            raise DeviceError("display is closed", transport="service")
        self._lost = False
        self._send(verb, body)
        return decode_reply(self._receive(verb, body), verb=verb)

    def _send(self, verb: str, body: bytes) -> None:
        import pynng

        try:
            self._sock.send(body)
        except pynng.Timeout as err:
            raise DeviceError(
                f"could not send '{verb}' to HoloPlay Service at {self.address} "
                f"within {self.timeout_s:g} s (service gone or connection lost)",
                transport="service",
            ) from err
        except pynng.MessageTooLarge as err:
            raise DeviceError(
                f"message too big for the service ({len(body)} bytes)", transport="service"
            ) from err
        except pynng.NNGException as err:
            raise DeviceError(
                f"sending '{verb}' to HoloPlay Service failed (broken pipe?): {err}",
                transport="service",
            ) from err

    def _receive(self, verb: str, body: bytes) -> bytes:
        import pynng

        try:
            return self._sock.recv()
        except pynng.Timeout as err:
            if self._lost or not self._sock.pipes:
                raise DeviceError(
                    f"connection to HoloPlay Service at {self.address} lost while waiting "
                    f"for the reply to '{verb}' (the service closed it or stopped)",
                    transport="service",
                ) from err
            hint = ""
            if len(body) > 1 << 20:
                hint = (
                    f"; {len(body)} bytes were sent and the connection is still up: a "
                    "service that refuses messages that big drops them without a reply"
                )
            raise DeviceError(
                f"no reply from HoloPlay Service at {self.address} within "
                f"{self.timeout_s:g} s to '{verb}'{hint}",
                transport="service",
            ) from err
        except (pynng.Closed, pynng.ConnectionReset, pynng.ConnectionAborted) as err:
            raise DeviceError(
                f"connection to HoloPlay Service lost (broken pipe): {err}", transport="service"
            ) from err
        except pynng.NNGException as err:
            raise DeviceError(
                f"HoloPlay Service request '{verb}' failed: {err}", transport="service"
            ) from err

    def _target(self) -> int:
        if self.target_display is None:
            try:
                self.target_display = pick_service_device(self.init_reply).index
            except DeviceError:
                self.target_display = 0
        return self.target_display

    def info(self) -> DisplayInfo:
        """``info``: the chosen device's calibration, default quilt and model.

        Returns
        -------
        DisplayInfo
            Calibration, default quilt (the device's, else its model's) and recognised model.
        """

        reply = self.request("info", {})
        device = pick_service_device(reply, self.target_display)
        if device.calibration is None:
            raise DeviceError("device has no calibration", code=4, transport="service")
        model = recognise(device.calibration, device.hwid)
        return DisplayInfo(
            transport="service",
            name=device.hardware_version,
            calibration=device.calibration,
            default_layout=device.default_layout or (model.quilt if model else None),
            hwid=device.hwid,
            index=device.index,
            state=device.state,
            version=str(reply.get("version", ""))[:64],
            address=self.address,
            model=model.key if model else "",
            extra={"windowCoords": device.window_coords, "devices": len(reply["devices"])},
        )

    def show(self, quilt, layout: QuiltLayout | None = None, *, encoding: str = "png") -> dict:
        """Send the quilt file's bytes (``source: bindata``) with its settings: holoplay-core's
        ``{vx, vy, aspect}`` plus the documented ``vtotal``, as numbers.

        Parameters
        ----------
        quilt : str, Path or numpy.ndarray
            A quilt file (its bytes are sent) or an array (sent as PNG).
        layout : QuiltLayout, optional
            Needed for an array, or a file without layout metadata or ``_qs`` name.
        encoding : str
            An array's encoding (:data:`~hol2lfd_qt.lgp.interface.ENCODINGS`): ``bmp``
            sends the raw pixels (fastest), ``png`` (default) Pillow's level-1 PNG.

        Returns
        -------
        dict
            The service's reply.
        """
        prepared = prepare_quilt(quilt, layout, encoding=encoding)
        lay = prepared.layout
        args = {
            "source": "bindata",
            "quilt": {
                "type": "image",
                "settings": {
                    "vx": int(lay.cols),
                    "vy": int(lay.rows),
                    "vtotal": int(lay.n_views),
                    "aspect": float(lay.aspect),
                },
            },
            "targetDisplay": self._target(),
        }
        return self.request("show", args, prepared.data)

    def wipe(self) -> dict:
        """Clear the display (``wipe``).

        Returns
        -------
        dict
            The service's reply.

        Raises
        ------
        DeviceError
            The request fails.
        """
        return self.request("wipe", {"targetDisplay": self._target()})

    def hide(self) -> None:
        """Stop showing our quilt (sends ``wipe``)."""
        self.wipe()

    def close(self) -> None:
        """Close the connection (idempotent)."""
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        if self._raw is not None:
            self._raw.close()
            self._raw = None
