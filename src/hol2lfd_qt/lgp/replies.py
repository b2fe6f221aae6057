"""One validation layer for what the Looking Glass services answer
(docs/looking_glass.md, "Replies and their limits").

HoloPlay Service replies (CBOR maps with an integer ``error``; ``info``/``init`` list
``devices``) and Bridge replies (JSON with typed nodes ``{name, type, value}``) are checked
here before anything reads them: size, nesting depth, types, finiteness and ranges. A
reply that fails is a :class:`~hol2lfd_qt.errors.DeviceError` naming the field, never a
traceback. Both device shapes are read: ``calibration`` and ``defaultQuilt`` as maps or
as JSON strings.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from hol2lfd_qt.errors import ConfigError, DeviceError, ParameterError
from hol2lfd_qt.io.jsontext import json_depth
from hol2lfd_qt.lgp.calibration import MAX_JSON_DEPTH, Calibration
from hol2lfd_qt.quilt.layout import QuiltLayout

#: Error codes of service replies.
ERROR_CODES = {
    0: "no error",
    1: "the request's CBOR could not be parsed",
    2: "command not understood",
    3: "no image could be read from the request's bin",
    4: "no Looking Glass connected (or no calibration)",
    5: "name not in the quilt cache",
    6: "app id sent too late",
    7: "not allowed",
}
#: Largest reply read from either service (bytes).
MAX_REPLY_BYTES = 8 << 20


@dataclass(frozen=True)
class ReportedDevice:
    """One display as a service reports it, validated.

    Attributes
    ----------
    hwid, hardware_version, state : str
    index : int
    calibration : Calibration or None
    default_layout : QuiltLayout or None
        From ``defaultQuilt`` (``tileX`` columns × ``tileY`` rows in ``quiltX`` ×
        ``quiltY`` pixels, shown at ``quiltAspect``).
    window_coords : tuple of int or None
    """

    hwid: str
    hardware_version: str
    index: int
    state: str
    calibration: Calibration | None
    default_layout: QuiltLayout | None
    window_coords: tuple[int, int] | None


def decode_reply(raw: bytes, *, verb: str = "?") -> dict:
    """Decode a HoloPlay Service CBOR reply.

    Parameters
    ----------
    raw : bytes
        The reply message.
    verb : str
        The request's verb, for the messages.

    Returns
    -------
    dict
        The reply map (``error`` 0).

    Raises
    ------
    DeviceError
        Empty, oversized or undecodable message; not a map with an integer ``error``;
        or ``error`` non-zero (then ``code`` is set and the message gives its meaning).
    """
    import cbor2

    if not raw:
        raise DeviceError(f"empty reply to '{verb}' (0 bytes)", transport="service")
    if len(raw) > MAX_REPLY_BYTES:
        raise DeviceError(f"reply to '{verb}' is {len(raw)} bytes, too big", transport="service")
    try:
        reply = cbor2.loads(raw)
    except (cbor2.CBORDecodeError, RecursionError) as err:
        raise DeviceError(
            f"undecodable reply to '{verb}' ({len(raw)} bytes): {err}", transport="service"
        ) from err
    if not isinstance(reply, dict) or "error" not in reply:
        raise DeviceError(
            f"reply to '{verb}' is not a map with an 'error' field", transport="service"
        )
    code = reply["error"]
    if isinstance(code, bool) or not isinstance(code, int) or abs(code) > 1 << 31:
        raise DeviceError(
            f"reply to '{verb}' has a non-integer error {str(code)[:40]!r}", transport="service"
        )
    if code != 0:
        meaning = ERROR_CODES.get(code, "unknown error code")
        raise DeviceError(
            f"HoloPlay Service answered '{verb}' with error {code} ({meaning})",
            code=code,
            transport="service",
        )
    return reply


def parse_bridge_reply(raw: bytes, endpoint: str) -> dict:
    """Decode a Bridge reply body (JSON text) into a dict.

    Parameters
    ----------
    raw : bytes
        The HTTP body.
    endpoint : str
        The endpoint called, for the messages.

    Returns
    -------
    dict
        The decoded reply (typed nodes kept).

    Raises
    ------
    DeviceError
        Empty, oversized, binary (not UTF-8), too deeply nested or invalid JSON, or not
        an object.
    """
    where = f"Bridge '{endpoint}'"
    if not raw.strip():
        raise DeviceError(
            f"{where} returned an empty body (unknown endpoint or failure)", transport="bridge"
        )
    if len(raw) > MAX_REPLY_BYTES:
        raise DeviceError(f"{where} returned over {MAX_REPLY_BYTES} bytes", transport="bridge")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise DeviceError(
            f"{where} returned binary data, not JSON text (byte {err.start})", transport="bridge"
        ) from err
    if json_depth(text) > MAX_JSON_DEPTH:
        raise DeviceError(
            f"{where} returned JSON nested deeper than {MAX_JSON_DEPTH} levels", transport="bridge"
        )
    try:
        reply = json.loads(text)
    except (json.JSONDecodeError, ValueError, RecursionError) as err:
        raise DeviceError(f"{where} returned non-JSON ({err})", transport="bridge") from err
    if not isinstance(reply, dict):
        raise DeviceError(
            f"{where} returned {type(reply).__name__}, not an object", transport="bridge"
        )
    return reply


parse_bridge_reply.max_bytes = MAX_REPLY_BYTES


def _text(value: Any, field: str, transport: str) -> str:
    if value is None:
        return ""
    if not isinstance(value, str | int | float) or isinstance(value, bool):
        raise DeviceError(
            f"device {field}: expected text, got {type(value).__name__}", transport=transport
        )
    return str(value)[:256]


def whole_number(
    value: Any, field: str, transport: str, *, low: int = 0, high: int = 1 << 20
) -> int:
    """A whole number in ``low..high`` from a number or numeric string.

    Parameters
    ----------
    value : object
        What the reply holds.
    field : str
        Its name, for the message (``index``, ``defaultQuilt.tileX``).
    transport : str
        ``service`` or ``bridge``.
    low, high : int
        Inclusive range.

    Returns
    -------
    int

    Raises
    ------
    DeviceError
        Naming the field and (up to 40 characters of) the value.
    """
    given = value
    if isinstance(value, bool):
        value = None
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            value = None
    ok = isinstance(value, int | float)
    if ok:
        try:
            ok = math.isfinite(float(value)) and value == int(value) and low <= value <= high
        except OverflowError:
            ok = False
    if not ok:
        raise DeviceError(
            f"device {field}: expected a whole number {low}..{high}, got {str(given)[:40]!r}",
            transport=transport,
        )
    return int(value)


def _json_map(value: Any, field: str, transport: str) -> dict | None:
    """A map given as a map or as a JSON string (both shapes the services use)."""
    if value is None or value == "":
        return None
    if isinstance(value, bytes | bytearray):
        value = bytes(value).decode("utf-8", "replace")
    if isinstance(value, str):
        if len(value) > 1 << 20 or json_depth(value) > MAX_JSON_DEPTH:
            raise DeviceError(f"device {field}: JSON too big or too deep", transport=transport)
        try:
            value = json.loads(value)
        except (json.JSONDecodeError, ValueError) as err:
            raise DeviceError(
                f"device {field} is not valid JSON: {err}", transport=transport
            ) from err
    if not isinstance(value, dict):
        raise DeviceError(
            f"device {field}: expected a map, got {type(value).__name__}", transport=transport
        )
    return value


def default_layout(value: Any, transport: str) -> QuiltLayout | None:
    """``defaultQuilt`` (map or JSON string) as a :class:`QuiltLayout`, validated.

    Parameters
    ----------
    value : object
        The device's ``defaultQuilt``: a map or a JSON string, or ``None``.
    transport : str
        ``service`` or ``bridge``, for the errors.

    Returns
    -------
    QuiltLayout or None
        ``None`` when the device gives none.

    Raises
    ------
    DeviceError
        Naming the field (``defaultQuilt.tileX``) that is missing or out of range.
    """
    quilt = _json_map(value, "defaultQuilt", transport)
    if quilt is None:
        return None
    cols = whole_number(quilt.get("tileX"), "defaultQuilt.tileX", transport, low=1, high=100)
    rows = whole_number(quilt.get("tileY"), "defaultQuilt.tileY", transport, low=1, high=100)
    width = whole_number(quilt.get("quiltX"), "defaultQuilt.quiltX", transport, low=1, high=65536)
    height = whole_number(quilt.get("quiltY"), "defaultQuilt.quiltY", transport, low=1, high=65536)
    aspect = quilt.get("quiltAspect")
    try:
        aspect = None if aspect is None else float(aspect)
        return QuiltLayout(cols, rows, width, height, quilt_aspect=aspect, partial=True)
    except (TypeError, ValueError, OverflowError, ParameterError) as err:
        raise DeviceError(f"device defaultQuilt: {err}", transport=transport) from err


def reported_device(device: Any, transport: str) -> ReportedDevice:
    """Validate one device map (already unwrapped from Bridge's typed nodes).

    Parameters
    ----------
    device : object
        One device map of a reply.
    transport : str
        ``service`` or ``bridge``, for the errors.

    Returns
    -------
    ReportedDevice

    Raises
    ------
    DeviceError
        Naming the field that is malformed; ``code=4`` for an unusable calibration.
    """
    if not isinstance(device, dict):
        raise DeviceError(
            f"device entry is {type(device).__name__}, not a map", transport=transport
        )
    hwid = _text(device.get("hwid"), "hwid", transport)
    calib = _json_map(device.get("calibration"), "calibration", transport)
    calibration = None
    if calib is not None:
        try:
            calibration = Calibration.from_visual_json(calib, hwid=hwid)
        except ConfigError as err:
            raise DeviceError(f"device calibration: {err}", code=4, transport=transport) from err
    coords = device.get("windowCoords")
    if isinstance(coords, dict):
        coords = [coords.get("x"), coords.get("y")]
    window = None
    if isinstance(coords, list | tuple) and len(coords) == 2:
        window = tuple(whole_number(c, "windowCoords", transport, low=-(1 << 20)) for c in coords)
    return ReportedDevice(
        hwid=hwid,
        hardware_version=_text(device.get("hardwareVersion"), "hardwareVersion", transport),
        index=whole_number(device.get("index", 0), "index", transport, high=1024),
        state=_text(device.get("state", "ok"), "state", transport) or "ok",
        calibration=calibration,
        default_layout=default_layout(device.get("defaultQuilt"), transport),
        window_coords=window,
    )


def bridge_device(payload: Any) -> ReportedDevice:
    """The first Looking Glass in an ``available_output_devices`` payload (a map or list of
    device maps, typed nodes already unwrapped), read as bridge.js reads it: the first
    whose ``hwid`` contains "LKG".

    Parameters
    ----------
    payload : object
        ``payload`` of the reply, typed nodes unwrapped.

    Returns
    -------
    ReportedDevice

    Raises
    ------
    DeviceError
        ``code=4`` when none is listed; a malformed entry names its field.
    """
    devices = list(payload.values()) if isinstance(payload, dict) else payload
    if not isinstance(devices, list):
        devices = []
    for device in devices[:64]:
        if isinstance(device, dict) and "LKG" in str(device.get("hwid", ""))[:256]:
            return reported_device(device, "bridge")
    raise DeviceError("Bridge reports no Looking Glass connected", code=4, transport="bridge")


def service_devices(reply: dict) -> list[ReportedDevice]:
    """Every device of a HoloPlay Service ``info``/``init`` reply, validated.

    Parameters
    ----------
    reply : dict
        A decoded ``info`` / ``init`` reply.

    Returns
    -------
    list of ReportedDevice
        At most 64.

    Raises
    ------
    DeviceError
        ``code=4`` when ``devices`` is missing or empty; a malformed entry names its field.
    """
    devices = reply.get("devices") if isinstance(reply, dict) else None
    if not isinstance(devices, list) or not devices:
        raise DeviceError(
            "no Looking Glass connected (the service lists no devices)", code=4, transport="service"
        )
    return [reported_device(d, "service") for d in devices[:64]]


def pick_service_device(reply: dict, index: int | None = None) -> ReportedDevice:
    """The device with ``index``, else the first calibrated one in state "ok".

    Parameters
    ----------
    reply : dict
        A decoded ``info`` / ``init`` reply.
    index : int, optional
        The device wanted (``targetDisplay``).

    Returns
    -------
    ReportedDevice

    Raises
    ------
    DeviceError
        ``code=4`` when no such device is listed.
    """
    devices = service_devices(reply)
    if index is not None:
        for d in devices:
            if d.index == index:
                return d
        raise DeviceError(f"no device with index {index}", code=4, transport="service")
    for d in devices:
        if d.state == "ok" and d.calibration is not None:
            return d
    raise DeviceError(
        f"no calibrated Looking Glass connected (device state {[d.state for d in devices]})",
        code=4,
        transport="service",
    )


def unwrap(value: Any, _depth: int = 0) -> Any:
    """Replace typed nodes ``{name, type, value}`` by their (recursively unwrapped) value.

    Parameters
    ----------
    value : object
        A decoded Bridge reply or part of one.
    _depth : int
        Current nesting (internal).

    Returns
    -------
    object
        The same structure with every typed node replaced by its value.

    Raises
    ------
    DeviceError
        For nesting deeper than 64 levels.
    """
    if _depth > 64:
        raise DeviceError("Bridge reply nested too deeply", transport="bridge")
    if isinstance(value, dict):
        if set(value) >= {"name", "type", "value"} and len(value) <= 3:
            return unwrap(value["value"], _depth + 1)
        return {k: unwrap(v, _depth + 1) for k, v in value.items()}
    if isinstance(value, list):
        return [unwrap(v, _depth + 1) for v in value]
    return value
