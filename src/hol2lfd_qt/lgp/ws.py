"""The little of RFC 6455 (WebSocket) that Bridge's event stream needs, on plain sockets.

Both ends: the mock Bridge's event source (:mod:`hol2lfd_qt.lgp.mock.events`) accepts
the upgrade and sends unmasked text frames; the Bridge client's subscriber
(:mod:`hol2lfd_qt.lgp.bridge_events`) upgrades, sends masked frames and reads the server's.
Text, close, ping and pong frames; fragmented messages are joined; extensions and
subprotocols are never negotiated. Every read has a deadline and a size limit.
"""

from __future__ import annotations

import base64
import hashlib
import os
import socket
import struct
import time

#: The GUID of RFC 6455 section 1.3 (the accept key is sha1(key + GUID), base64).
GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
TEXT, BINARY, CLOSE, PING, PONG, CONTINUATION = 0x1, 0x2, 0x8, 0x9, 0xA, 0x0
#: Largest handshake (request or response head) read, bytes.
MAX_HEAD = 16 << 10
#: Largest message read, bytes.
MAX_MESSAGE = 1 << 20


class WebSocketError(Exception):
    """A peer broke the protocol, closed, or did not answer in time (message says which)."""


def accept_key(key: str) -> str:
    """``Sec-WebSocket-Accept`` for a client's ``Sec-WebSocket-Key``.

    Parameters
    ----------
    key : str
        The client's key (base64 of 16 bytes).

    Returns
    -------
    str
        base64 of sha1(key + :data:`GUID`).
    """
    return base64.b64encode(hashlib.sha1((key + GUID).encode("ascii")).digest()).decode("ascii")


def encode_frame(payload: bytes, opcode: int = TEXT, *, mask: bool = False) -> bytes:
    """One final frame carrying ``payload``.

    Parameters
    ----------
    payload : bytes
    opcode : int
        :data:`TEXT`, :data:`BINARY`, :data:`CLOSE`, :data:`PING` or :data:`PONG`.
    mask : bool
        Mask with a random key (what a client sends).

    Returns
    -------
    bytes
    """
    head = bytearray([0x80 | opcode])
    n = len(payload)
    bit = 0x80 if mask else 0
    if n < 126:
        head.append(bit | n)
    elif n < 1 << 16:
        head.append(bit | 126)
        head += struct.pack(">H", n)
    else:
        head.append(bit | 127)
        head += struct.pack(">Q", n)
    if not mask:
        return bytes(head) + payload
    key = os.urandom(4)
    return bytes(head) + key + _unmask(payload, key)


def _unmask(data: bytes, key: bytes) -> bytes:
    if not data:
        return b""
    repeated = (key * (len(data) // 4 + 1))[: len(data)]
    return (int.from_bytes(data, "big") ^ int.from_bytes(repeated, "big")).to_bytes(
        len(data), "big"
    )


class Connection:
    """A socket with a read buffer, deadlines and the frame reader.

    Parameters
    ----------
    sock : socket.socket
        Connected stream socket (owned: :meth:`close` closes it).
    masked : bool
        Whether frames *this* end sends are masked (True for a client).
    """

    def __init__(self, sock: socket.socket, *, masked: bool):
        self.sock = sock
        self.masked = masked
        self._buffer = bytearray()
        self.closed = False

    def _fill(self, deadline: float | None) -> None:
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            raise WebSocketError("timed out")
        try:
            self.sock.settimeout(left)
            chunk = self.sock.recv(65536)
        except TimeoutError as err:
            raise WebSocketError("timed out") from err
        except OSError as err:
            raise WebSocketError(f"connection failed: {err}") from err
        if not chunk:
            raise WebSocketError("connection closed by the peer")
        self._buffer += chunk

    def read_exact(self, n: int, deadline: float | None) -> bytes:
        """Exactly ``n`` bytes.

        Parameters
        ----------
        n : int
        deadline : float or None
            ``time.monotonic()`` by which they must have come (None: no limit).

        Returns
        -------
        bytes
        """
        while len(self._buffer) < n:
            self._fill(deadline)
        out = bytes(self._buffer[:n])
        del self._buffer[:n]
        return out

    def read_head(self, deadline: float | None) -> bytes:
        """An HTTP head, up to and including the blank line (at most :data:`MAX_HEAD`).

        Parameters
        ----------
        deadline : float or None
            ``time.monotonic()`` by which it must have come.

        Returns
        -------
        bytes
        """
        while True:
            end = self._buffer.find(b"\r\n\r\n")
            if end >= 0:
                head = bytes(self._buffer[: end + 4])
                del self._buffer[: end + 4]
                return head
            if len(self._buffer) > MAX_HEAD:
                raise WebSocketError(f"handshake longer than {MAX_HEAD} bytes")
            self._fill(deadline)

    def send(self, payload: bytes, opcode: int = TEXT) -> None:
        """Send one frame (raises :class:`WebSocketError` when the peer is gone).

        Parameters
        ----------
        payload : bytes
        opcode : int
        """
        try:
            self.sock.settimeout(5.0)
            self.sock.sendall(encode_frame(payload, opcode, mask=self.masked))
        except OSError as err:
            raise WebSocketError(f"send failed: {err}") from err

    def send_text(self, text: str) -> None:
        """Send ``text`` as one UTF-8 text frame.

        Parameters
        ----------
        text : str
        """
        self.send(text.encode("utf-8"), TEXT)

    def read_message(self, deadline: float | None = None) -> tuple[int, bytes]:
        """The next data message ``(opcode, payload)``; answers pings on the way.

        A timeout may leave a frame half read: after one, only close the connection.

        Parameters
        ----------
        deadline : float or None
            ``time.monotonic()`` by which it must have come (None: wait).

        Returns
        -------
        (int, bytes)
            Opcode (text or binary) and the joined payload.

        Raises
        ------
        WebSocketError
            A close frame (the close is answered), a frame too large, a protocol error,
            a timeout or a closed connection.
        """
        parts: list[bytes] = []
        first_opcode = None
        while True:
            fin, opcode, payload = self._read_frame(deadline)
            if opcode == PING:
                self.send(payload, PONG)
                continue
            if opcode == PONG:
                continue
            if opcode == CLOSE:
                self.close(payload[:2] or b"\x03\xe8")
                raise WebSocketError("closed by the peer")
            if opcode not in (TEXT, BINARY, CONTINUATION):
                raise WebSocketError(f"unknown opcode {opcode}")
            if (opcode == CONTINUATION) != (first_opcode is not None):
                raise WebSocketError("bad fragment sequence")
            first_opcode = first_opcode if first_opcode is not None else opcode
            parts.append(payload)
            if sum(map(len, parts)) > MAX_MESSAGE:
                raise WebSocketError(f"message longer than {MAX_MESSAGE} bytes")
            if fin:
                return first_opcode, b"".join(parts)

    def _read_frame(self, deadline: float | None) -> tuple[bool, int, bytes]:
        b0, b1 = self.read_exact(2, deadline)
        if b0 & 0x70:
            raise WebSocketError("reserved bits set (no extension was negotiated)")
        n = b1 & 0x7F
        if n == 126:
            (n,) = struct.unpack(">H", self.read_exact(2, deadline))
        elif n == 127:
            (n,) = struct.unpack(">Q", self.read_exact(8, deadline))
        if n > MAX_MESSAGE:
            raise WebSocketError(f"frame of {n} bytes is too large")
        opcode = b0 & 0x0F
        if opcode >= 0x8 and (n > 125 or not b0 & 0x80):
            raise WebSocketError("control frame too long or fragmented")
        key = self.read_exact(4, deadline) if b1 & 0x80 else None
        if (key is not None) == self.masked:  # each end masks what the other does not
            raise WebSocketError("frame masking is the wrong way round")
        payload = self.read_exact(n, deadline)
        return bool(b0 & 0x80), opcode, _unmask(payload, key) if key else payload

    def abort(self) -> None:
        """Shut the socket down without a close frame: a read blocked in another thread
        returns (the owner then calls :meth:`close`)."""
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass

    def close(self, code: bytes = b"\x03\xe8") -> None:
        """Send a close frame (best effort) and close the socket.

        Parameters
        ----------
        code : bytes
            The close frame's payload (status 1000 by default).
        """
        if self.closed:
            return
        self.closed = True
        try:
            self.sock.settimeout(1.0)
            self.sock.sendall(encode_frame(code, CLOSE, mask=self.masked))
        except OSError:
            pass
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.sock.close()


def parse_head(head: bytes) -> tuple[str, dict[str, str]]:
    """The first line and the headers (names lower-cased) of an HTTP head.

    Parameters
    ----------
    head : bytes

    Returns
    -------
    (str, dict)

    Raises
    ------
    WebSocketError
        Not ASCII text, or a header line without a colon.
    """
    try:
        text = head.decode("latin-1")
    except UnicodeDecodeError as err:  # pragma: no cover (latin-1 decodes any byte)
        raise WebSocketError("handshake is not text") from err
    lines = text.split("\r\n")
    headers = {}
    for line in lines[1:]:
        if not line:
            continue
        name, sep, value = line.partition(":")
        if not sep:
            raise WebSocketError(f"bad handshake header {line[:60]!r}")
        headers[name.strip().lower()] = value.strip()
    return lines[0], headers


def client_handshake(
    host: str, port: int, path: str, *, timeout_s: float
) -> tuple[Connection, float]:
    """Open ``ws://host:port/path``: connect, upgrade, check the accept key.

    Parameters
    ----------
    host : str
    port : int
    path : str
    timeout_s : float
        For the connect and the upgrade together.

    Returns
    -------
    (Connection, float)
        The open connection (client side, masked) and the deadline left unused.

    Raises
    ------
    WebSocketError
        Refused, timed out (the whole exchange within ``timeout_s``), or not a
        WebSocket upgrade (status, accept key).
    """
    deadline = time.monotonic() + timeout_s
    try:
        sock = socket.create_connection((host, port), timeout=timeout_s)
    except OSError as err:
        raise WebSocketError(f"cannot connect to {host}:{port}: {err}") from err
    conn = Connection(sock, masked=True)
    key = base64.b64encode(os.urandom(16)).decode("ascii")
    request = (
        f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
        f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
    )
    try:
        sock.sendall(request.encode("ascii"))
        first, headers = parse_head(conn.read_head(deadline))
    except (OSError, WebSocketError) as err:
        conn.close()
        raise WebSocketError(f"no WebSocket handshake from {host}:{port}: {err}") from err
    parts = first.split(" ", 2)
    if len(parts) < 2 or parts[1] != "101":
        conn.close()
        raise WebSocketError(f"{host}:{port}{path} refused the upgrade ({first[:60]!r})")
    if headers.get("sec-websocket-accept") != accept_key(key):
        conn.close()
        raise WebSocketError(f"{host}:{port} answered a wrong Sec-WebSocket-Accept")
    return conn, deadline


def server_handshake(conn: Connection, *, path: str, deadline: float) -> bool:
    """Answer a client's upgrade request for ``path`` (101), or refuse it (400/404).

    Parameters
    ----------
    conn : Connection
        Server side, just accepted.
    path : str
        The path served (``/event_source``).
    deadline : float
        ``time.monotonic()`` by which the request must have come.

    Returns
    -------
    bool
        Whether the connection is now a WebSocket (if not, it is closed).
    """
    try:
        first, headers = parse_head(conn.read_head(deadline))
    except WebSocketError:  # closed, silent or not HTTP: hang up
        _refuse(conn, "400 Bad Request")
        return False
    parts = first.split(" ")
    key = headers.get("sec-websocket-key", "")
    if len(parts) != 3 or parts[0] != "GET" or parts[1].split("?")[0] != path:
        _refuse(conn, "404 Not Found")
        return False
    if headers.get("upgrade", "").lower() != "websocket" or not key:
        _refuse(conn, "400 Bad Request")
        return False
    reply = (
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        f"Sec-WebSocket-Accept: {accept_key(key)}\r\n\r\n"
    )
    try:
        conn.sock.sendall(reply.encode("ascii"))
    except OSError:
        conn.closed = True
        conn.sock.close()
        return False
    return True


def _refuse(conn: Connection, status: str) -> None:
    try:
        conn.sock.sendall(f"HTTP/1.1 {status}\r\nContent-Length: 0\r\n\r\n".encode("ascii"))
    except OSError:
        pass
    conn.closed = True
    conn.sock.close()
