"""A HoloPlay Service peer's first answer, read with plain sockets before NNG dials.

For tcp:// and ws:// addresses: a TCP connect, then the protocol's opening (NNG's SP
header for Req0 on tcp://, a websocket upgrade with the ``rep.sp.nanomsg.org``
subprotocol on ws://) and the peer's first bytes, all before one deadline. "Nothing
listens", "does not answer" and "speaks another protocol" are told apart without ever
leaving NNG a dial to a silent peer (closing such a socket could hang the process at
exit: issue 25, item 8).
"""

from __future__ import annotations

import base64
import os
import socket
import time
from collections.abc import Callable
from urllib.parse import urlsplit

from hol2lfd_qt.errors import DeviceError

#: NNG's SP header for a Req0 socket (protocol 48) and what a peer's starts with.
SP_REQ0 = b"\x00SP\x00\x00\x30\x00\x00"
SP_MAGIC = b"\x00SP\x00"


def probe_peer(
    address: str,
    deadline: float,
    timeout_s: float,
    not_running: Callable[[Exception], DeviceError],
    silent: Callable[[], DeviceError],
) -> None:
    """Check that the peer at ``address`` speaks first as the service would.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` or ``ws://HOST:PORT/PATH`` (others: nothing to do).
    deadline : float
        ``time.monotonic()`` by which it must have answered.
    timeout_s : float
        For the messages.
    not_running, silent : callable
        Build the errors for a refused connection and for silence.

    Raises
    ------
    DeviceError
        Refused, unreachable, silent until the deadline, or answering something else.
    """
    parts = urlsplit(address)
    if parts.scheme not in ("tcp", "ws") or not parts.hostname:
        return
    try:
        sock = socket.create_connection(
            (parts.hostname, parts.port or 80), timeout=max(deadline - time.monotonic(), 0.001)
        )
    except ConnectionRefusedError as err:
        raise not_running(err) from err
    except OSError as err:
        raise DeviceError(
            f"cannot connect to HoloPlay Service at {address} within {timeout_s:g} s: {err}",
            transport="service",
        ) from err
    with sock:
        answer = _first_answer(sock, parts, deadline, address)
    expected = SP_MAGIC if parts.scheme == "tcp" else b"HTTP/1.1 101"
    if answer is None:
        raise silent()
    if not answer.startswith(expected):
        raise DeviceError(
            f"HoloPlay Service at {address} answered {answer[:12]!r}, which is not the "
            f"service's protocol (expected {expected!r}...)",
            transport="service",
        )


def _first_answer(sock: socket.socket, parts, deadline: float, address: str) -> bytes | None:
    """Send the protocol's opening and read the peer's first bytes (None: silence)."""
    if parts.scheme == "tcp":
        opening, want = SP_REQ0, 8
    else:
        key = base64.b64encode(os.urandom(16)).decode("ascii")
        opening = (
            f"GET {parts.path or '/'} HTTP/1.1\r\nHost: {parts.netloc}\r\n"
            "Upgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
            "Sec-WebSocket-Protocol: rep.sp.nanomsg.org\r\n\r\n"
        ).encode("ascii")
        want = 12
    got = b""
    try:
        sock.sendall(opening)
        while len(got) < want:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            sock.settimeout(left)
            chunk = sock.recv(want - len(got))
            if not chunk:
                break
            got += chunk
    except TimeoutError:
        return None
    except OSError as err:
        raise DeviceError(
            f"HoloPlay Service at {address} dropped the connection: {err}", transport="service"
        ) from err
    return got
