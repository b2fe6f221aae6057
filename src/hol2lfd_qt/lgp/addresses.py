"""What an NNG address (HoloPlay Service, its mock) must look like, checked before use."""

from __future__ import annotations

from urllib.parse import urlsplit

SCHEMES = ("ipc", "inproc", "tcp", "tcp4", "tcp6", "ws")


def address_problem(address: str) -> str | None:
    """What is wrong with an NNG address, in words (None: nothing).

    Parameters
    ----------
    address : str
        ``ipc:///path``, ``inproc://name``, ``tcp://HOST:PORT`` or ``ws://HOST:PORT/PATH``.

    Returns
    -------
    str or None
        E.g. ``"port 'x' is not a number 0..65535"``.

    Examples
    --------
    >>> address_problem("tcp://127.0.0.1:5555") is None
    True
    >>> address_problem("tcp://127.0.0.1:x")
    "port 'x' is not a number 0..65535"
    """
    expected = "expected ipc:///PATH, tcp://HOST:PORT or ws://HOST:PORT/PATH"
    scheme, sep, rest = address.partition("://")
    if not sep or scheme not in SCHEMES:
        return expected
    if scheme in ("ipc", "inproc"):
        return None if rest else f"{scheme}:// needs a path or name"
    parts = urlsplit(address)
    if not parts.hostname:
        return f"no host ({expected})"
    port = parts.netloc.rpartition(":")[2] if ":" in parts.netloc.rpartition("]")[2] else ""
    if scheme != "ws" and not port:
        return "no port (tcp://HOST:PORT)"
    if port and not (port.isdigit() and int(port) <= 65535):
        return f"port {port[:20]!r} is not a number 0..65535"
    return None
