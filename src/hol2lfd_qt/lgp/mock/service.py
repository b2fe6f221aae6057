"""A HoloPlay Service stand-in: CBOR over NNG on loopback (docs/looking_glass.md,
"The mock device").

:class:`MockService` is a real NNG rep server (pynng ``Rep0``) on a short temporary ipc
path (``ipc:///tmp/h2l-xxxxxxxx.ipc``), or on a loopback address given
(``tcp://127.0.0.1:0``, ``ws://127.0.0.1:0/driver``: port 0 picks a free port; the vendor's
holoplay-core dials ``ws://localhost:11222/driver``). It answers every message as
holoplay-core encodes it: ``bin`` null (or absent, or an empty text) for verbs without
data; ``show`` settings ``{vx, vy, aspect}`` with or without ``vtotal``, as numbers or as
numeric strings; ``cache`` (optionally shown at once), ``show`` from the cache (settings
optional), ``check``, ``delete``, ``wipe``, ``hide``, ``info``, ``init``. ``info``/``init``
report the chosen model (template calibration, default quilt, hardware version).

Every error code can be produced: 1 (bad CBOR), 2 (unknown verb / malformed command),
3 (unreadable image or tile geometry), 4 (``no_device=True``), 5 (unknown cache name),
6 (``init`` after other commands), and any code with :meth:`MockService.fail_next`.
``respond=False`` records requests and never answers (timeouts); ``max_message_bytes``
makes NNG drop larger messages. Every request is appended to ``.received``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import secrets
import threading
import time
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlsplit

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.lgp.addresses import address_problem
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.models import get_model

LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")
VERBS = ("init", "info", "show", "wipe", "hide", "cache", "check", "delete")


def short_ipc_address() -> str:
    """A fresh ``ipc:///tmp/h2l-<8 hex>.ipc`` address (Unix socket paths must be short).

    Returns
    -------
    str
    """
    return f"ipc:///tmp/h2l-{secrets.token_hex(4)}.ipc"


def check_loopback(address: str) -> str:
    """Return ``address`` if it listens on loopback only (or is an ipc path).

    Parameters
    ----------
    address : str
        ``ipc://``, ``inproc://``, ``tcp://`` or ``ws://`` address.

    Returns
    -------
    str
        ``address`` unchanged.

    Raises
    ------
    ParameterError
        For a tcp:// or ws:// address on any other interface (0.0.0.0, a LAN address).
    """

    problem = address_problem(address)
    if problem:
        raise ParameterError(f"{address!r:.80}: {problem}", field="address")
    if address.startswith(("ipc://", "inproc://")):
        return address
    host = urlsplit(address).hostname
    if host not in ("127.0.0.1", "localhost", "::1"):
        raise ParameterError(
            f"the mock listens on loopback only (127.0.0.1, localhost, ::1), not {host!r}",
            field="address",
        )
    return address


@dataclass
class ReceivedRequest:
    """One request as the mock saw it.

    ``raw`` is the exact message; ``request`` the decoded CBOR (``None`` if undecodable);
    ``verb``/``args``/``bin`` its parts; ``image`` the decoded pixels of a ``show``
    (uint8 array) or ``None``; ``error`` the code the mock replied with (``None`` when it
    did not reply).
    """

    raw: bytes
    request: Any = None
    verb: str | None = None
    args: dict = field(default_factory=dict)
    bin: bytes = b""
    image: Any = None
    error: int | None = None
    time: float = 0.0


@dataclass(frozen=True)
class Shown:
    """What the mock display shows now: the image, its settings and its cache name."""

    image: Any
    settings: dict
    name: str = ""


class MockService:
    """A HoloPlay Service stand-in speaking CBOR over NNG (see the module docstring).

    Parameters
    ----------
    address : str, optional
        ipc, or tcp/ws on loopback (default: a fresh short ipc path).
    model : str, optional
        Catalogue key (``"go"``, ``"gen3-16-portrait"``...): its template calibration,
        default quilt and hardware version. Default: a real Portrait's calibration.
    calibration : Calibration, optional
        Overrides the model's calibration.
    no_device, respond, reply_delay_s, default_quilt_as_string, version, max_message_bytes
        Fault and shape switches (see the module docstring).

    Examples
    --------
    >>> with MockService(model="go") as mock:            # doctest: +SKIP
    ...     with ServiceDisplay(mock.address) as lkg:
    ...         lkg.show("scene_qs11x6a0.5625.png")
    ...     assert mock.received[-1].verb == "show"
    """

    def __init__(
        self,
        address: str | None = None,
        *,
        model: str | None = None,
        calibration: Calibration | None = None,
        no_device: bool = False,
        respond: bool = True,
        reply_delay_s: float = 0.0,
        default_quilt_as_string: bool = False,
        version: str = "1.2.4-mock",
        max_message_bytes: int = 0,
    ):
        self.requested_address = check_loopback(address or short_ipc_address())
        self.address = self.requested_address
        self.model = get_model(model or "portrait")
        default = Calibration.portrait_mock() if model is None else self.model.calibration
        self.calibration = calibration or default
        self.no_device = no_device
        self.respond = respond
        self.reply_delay_s = reply_delay_s
        self.default_quilt_as_string = default_quilt_as_string
        self.version = version
        self.max_message_bytes = int(max_message_bytes)  # 0: unlimited (NNG drops larger)
        self.received: list[ReceivedRequest] = []
        self.cache: dict[str, tuple[bytes, dict]] = {}
        self.showing: Shown | None = None
        self._fail_next: list[int] = []
        self._sock = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._busy_pipes: set = set()

    # ---- lifecycle ----
    def start(self) -> MockService:
        """Listen and answer from a thread; returns ``self``.

        Returns
        -------
        MockService
            ``self``, listening (``address`` holds the port picked for ``:0``).
        """
        import pynng

        sock = pynng.Rep0(recv_timeout=50, recv_max_size=self.max_message_bytes)
        listener = sock.listen(self.requested_address)
        if self.requested_address.startswith(("tcp://", "ws://")):
            host_port = str(listener.local_address)  # "127.0.0.1:40123"
            port = host_port.rsplit(":", 1)[1]
            scheme, rest = self.requested_address.split("://", 1)
            hostpart, slash, path = rest.partition("/")
            host = hostpart.rsplit(":", 1)[0]
            self.address = f"{scheme}://{host}:{port}{slash}{path}"
        self._sock = sock
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="MockService", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop answering, close the socket, remove the ipc file."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        if self.requested_address.startswith("ipc://"):
            with contextlib.suppress(OSError):
                os.unlink(self.requested_address[len("ipc://") :])

    def __enter__(self) -> MockService:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def fail_next(self, code: int) -> None:
        """Answer the next request with error ``code`` whatever it is.

        Parameters
        ----------
        code : int
            The error code replied (see ``ERROR_CODES`` of :mod:`hol2lfd_qt.lgp.service`).
        """
        with self._lock:
            self._fail_next.append(int(code))

    @property
    def shown(self) -> list[ReceivedRequest]:
        """The successful ``show`` requests, oldest first."""
        return [r for r in self.received if r.verb == "show" and r.error == 0]

    # ---- server loop ----
    def _serve(self) -> None:
        import cbor2
        import pynng

        while not self._stop.is_set():
            try:
                msg = self._sock.recv_msg()
            except pynng.Timeout:
                continue
            except pynng.NNGException:
                break
            record = ReceivedRequest(raw=msg.bytes, time=time.monotonic())
            try:
                pipe_id = msg.pipe.id
            except (pynng.NNGException, KeyError, AttributeError):  # pipe already gone
                pipe_id = None
            reply = self._handle(record, pipe_id)
            with self._lock:
                self.received.append(record)
            if not self.respond:
                continue
            if self.reply_delay_s:
                time.sleep(self.reply_delay_s)
            record.error = reply["error"]
            with contextlib.suppress(pynng.NNGException):
                self._sock.send(cbor2.dumps(reply))

    # ---- replies ----
    def device_map(self) -> dict:
        """The ``devices[0]`` map of ``info``/``init`` replies.

        Returns
        -------
        dict
            hwid, index, state, hardwareVersion, calibration (map), defaultQuilt (map, or a
            JSON string with ``default_quilt_as_string``), windowCoords.
        """
        cal = self.calibration
        lay = self.model.reported_quilt
        quilt = {
            "quiltAspect": lay.aspect,
            "quiltX": lay.width,
            "quiltY": lay.height,
            "tileX": lay.cols,
            "tileY": lay.rows,
        }
        return {
            "state": "ok",
            "hwid": cal.hwid,
            "hardwareVersion": self.model.hardware_version,
            "index": 0,
            "windowCoords": [1920, 0],
            "calibration": cal.to_visual_json(),
            "defaultQuilt": json.dumps(quilt) if self.default_quilt_as_string else quilt,
        }

    def _info(self) -> dict:
        devices = [] if self.no_device else [self.device_map()]
        return {"error": 0, "version": self.version, "devices": devices}

    def _parse(self, record: ReceivedRequest) -> int | None:
        """Decode the request into ``record``; an error code when it cannot be used."""
        import cbor2

        try:
            request = cbor2.loads(record.raw)
        except (cbor2.CBORDecodeError, RecursionError):
            return 1
        record.request = request
        if not isinstance(request, dict):
            return 2
        cmd = request.get("cmd")
        if not isinstance(cmd, dict) or len(cmd) != 1:
            return 2
        verb, args = next(iter(cmd.items()))
        record.verb = verb if isinstance(verb, str) else None
        record.args = args if isinstance(args, dict) else {}
        data = request.get("bin")
        if data is None or data == "":  # holoplay-core: null, or '' for no bytes
            data = b""
        if not isinstance(data, bytes):
            return 2
        record.bin = data
        if record.verb is None or not isinstance(args, dict):
            return 2
        return None

    def _handle(self, record: ReceivedRequest, pipe_id: Any = None) -> dict:
        problem = self._parse(record)
        with self._lock:
            forced = self._fail_next.pop(0) if self._fail_next else None
        if forced is not None:
            return {"error": forced}
        if problem is not None:
            return {"error": problem}
        verb, args = record.verb, record.args
        if verb == "init":
            if pipe_id in self._busy_pipes:
                return {"error": 6}  # app id sent after other commands
            return self._info()
        self._busy_pipes.add(pipe_id)
        if verb == "info":
            return self._info()
        if verb not in VERBS:
            return {"error": 2}
        if self.no_device:
            return {"error": 4}
        if verb in ("wipe", "hide"):
            self.showing = None
            return {"error": 0}
        if verb in ("check", "delete"):
            return self._check_or_delete(verb, args.get("name"))
        if verb == "cache":
            return self._cache(record, args)
        return self._show(record, args)

    def _check_or_delete(self, verb: str, name: Any) -> dict:
        if not isinstance(name, str) or name not in self.cache:
            return {"error": 5}
        if verb == "delete":
            del self.cache[name]
        return {"error": 0}

    def _cache(self, record: ReceivedRequest, args: dict) -> dict:
        quilt = args.get("quilt")
        if not isinstance(quilt, dict) or quilt.get("type", "image") != "image":
            return {"error": 2}
        name = quilt.get("name")
        settings = _settings(quilt.get("settings"))
        if not isinstance(name, str) or not name or settings is None:
            return {"error": 2}
        image = self._decode_image(record.bin)
        if image is None or not _splits(image, settings):
            return {"error": 3}
        self.cache[name] = (record.bin, settings)
        if args.get("show") is True:
            record.image = image
            self.showing = Shown(image, settings, name)
        return {"error": 0}

    def _show(self, record: ReceivedRequest, args: dict) -> dict:
        quilt = args.get("quilt")
        if not isinstance(quilt, dict):
            return {"error": 2}
        source = args.get("source")
        name = ""
        if source == "cache":
            name = quilt.get("name")
            if not isinstance(name, str) or name not in self.cache:
                return {"error": 5}
            data, settings = self.cache[name]
            if quilt.get("settings") is not None:
                settings = _settings(quilt.get("settings"))
        elif source == "bindata":
            if quilt.get("type", "image") != "image":
                return {"error": 2}
            data, settings = record.bin, _settings(quilt.get("settings"))
        else:
            return {"error": 2}
        if settings is None:
            return {"error": 2}
        image = self._decode_image(data)
        if image is None or not _splits(image, settings):
            return {"error": 3}
        record.image = image
        self.showing = Shown(image, settings, name)
        return {"error": 0}

    @staticmethod
    def _decode_image(data: bytes):
        """Decode PNG / JPEG / BMP bytes to a uint8 array, or ``None``."""
        if not data:
            return None
        import numpy as np
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(io.BytesIO(data)) as img:
                if img.format not in ("PNG", "JPEG", "BMP"):
                    return None
                if img.width * img.height > 16384 * 16384:
                    return None
                return np.asarray(img.convert("RGB"))
        except (UnidentifiedImageError, OSError, ValueError, Image.DecompressionBombError):
            return None


def _number(value: Any) -> float | None:
    """A finite number from a number or a numeric string (as holoplay-core's quilt loader
    sends the form's values), else ``None``."""
    if isinstance(value, bool):
        return None
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            return None
    if not isinstance(value, int | float):
        return None
    try:
        value = float(value)
    except OverflowError:
        return None
    return value if value == value and abs(value) < 1e9 else None


def _settings(raw: Any) -> dict | None:
    """``{vx, vy, vtotal, aspect}`` from a show/cache ``settings`` map, or ``None`` when it
    is not usable. ``vtotal`` defaults to vx·vy and must equal it; ``aspect`` is optional
    (the service then uses the device's)."""
    if not isinstance(raw, dict):
        return None
    vx, vy = _number(raw.get("vx")), _number(raw.get("vy"))
    if vx is None or vy is None or vx != int(vx) or vy != int(vy) or vx < 1 or vy < 1:
        return None
    vtotal = _number(raw.get("vtotal", vx * vy))
    if vtotal is None or vtotal != vx * vy:
        return None
    out = {"vx": int(vx), "vy": int(vy), "vtotal": int(vtotal)}
    if raw.get("aspect") is not None:
        aspect = _number(raw.get("aspect"))
        if aspect is None or not aspect > 0:
            return None
        out["aspect"] = aspect
    return out


def _splits(image, settings: dict) -> bool:
    """Whether the image holds vx × vy whole tiles. A remainder of at most 0.1 % of a side
    is allowed (the Gen1 default, 4096 px in 5 columns, leaves one unused pixel column)."""
    h, w = image.shape[:2]
    for side, n in ((w, settings["vx"]), (h, settings["vy"])):
        if side < n or side % n > side * 0.001:
            return False
    return True
