"""Display calibration of a Looking Glass (the ``visual.json`` values).

One frozen :class:`Calibration`, read from

- a ``visual.json`` file or dict (the Portrait's USB drive ``LKG_calibration/visual.json``),
- a HoloPlay Service ``info`` reply (``devices[i].calibration``, a map or a JSON string),
- the HID page format of older units (a u32 big-endian length, then the JSON text, in
  64-byte pages),

with the derived lenticular quantities of docs/looking_glass.md (``pitch_prime``, ``tilt``,
``subp``). Angles in the file are degrees; they keep a ``_deg`` suffix here.
"""

from __future__ import annotations

import json
import math
import struct
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from hol2lfd_qt.errors import ConfigError, DeviceError, FileRefusedError
from hol2lfd_qt.io.jsontext import json_depth
from hol2lfd_qt.io.readfile import read_limited

#: visual.json key → (Calibration field, type)
_NUMERIC_KEYS = {
    "pitch": ("pitch", float),
    "slope": ("slope", float),
    "center": ("center", float),
    "fringe": ("fringe", float),
    "viewCone": ("view_cone_deg", float),
    "invView": ("inv_view", bool),
    "verticalAngle": ("vertical_angle_deg", float),
    "DPI": ("dpi", float),
    "screenW": ("screen_w", int),
    "screenH": ("screen_h", int),
    "flipImageX": ("flip_image_x", bool),
    "flipImageY": ("flip_image_y", bool),
    "flipSubp": ("flip_subp", bool),
}
_REQUIRED = ("pitch", "slope", "center", "DPI", "screenW", "screenH")
HID_PAGE_SIZE = 64


@dataclass(frozen=True)
class Calibration:
    """Lenticular calibration of one display.

    Attributes mirror visual.json: ``pitch`` (lenticules per inch), ``slope``, ``center``
    (phase offset), ``dpi``, ``screen_w``/``screen_h`` (panel pixels), ``inv_view``,
    ``view_cone_deg``, ``flip_image_x``/``flip_image_y``, ``flip_subp``, ``fringe``,
    ``vertical_angle_deg``, ``config_version``, ``serial``; ``hwid`` comes from the service
    or USB, not from the file.
    """

    pitch: float
    slope: float
    center: float
    dpi: float
    screen_w: int
    screen_h: int
    inv_view: bool = True
    view_cone_deg: float = 40.0
    flip_image_x: bool = False
    flip_image_y: bool = False
    flip_subp: bool = False
    fringe: float = 0.0
    vertical_angle_deg: float = 0.0
    config_version: str = "3.0"
    serial: str = ""
    hwid: str = ""
    cell_pattern_mode: int = 0
    subpixel_cells: tuple[tuple[float, float, float, float, float, float], ...] = ()

    def __post_init__(self) -> None:
        for name in (
            "pitch",
            "slope",
            "center",
            "dpi",
            "view_cone_deg",
            "fringe",
            "vertical_angle_deg",
        ):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError("expected a finite number", field=name)
        if self.slope == 0:
            raise ConfigError("slope must not be zero", field="slope")
        if self.dpi <= 0:
            raise ConfigError(f"DPI must be positive, got {self.dpi}", field="DPI")
        if isinstance(self.cell_pattern_mode, bool) or self.cell_pattern_mode not in range(5):
            raise ConfigError(
                f"expected a cell pattern mode 0-4, got {self.cell_pattern_mode!r}",
                field="CellPatternMode",
            )
        cells = tuple(tuple(float(x) for x in cell) for cell in self.subpixel_cells)
        if any(len(c) != 6 or not all(math.isfinite(x) for x in c) for c in cells):
            raise ConfigError(
                "expected cells of six finite offsets (R, G, B × x, y)", field="subpixelCells"
            )
        object.__setattr__(self, "subpixel_cells", cells)
        if self.screen_w < 1 or self.screen_h < 1:
            raise ConfigError(
                f"screen size must be positive, got {self.screen_w}×{self.screen_h}",
                field="screenW",
            )

    # ---- derived lenticular quantities (docs/looking_glass.md, "Native image") ----
    @property
    def pitch_prime(self) -> float:
        """pitch′ = pitch · screenW / DPI · cos(atan(1 / slope)): lenticules across the panel."""
        return self.pitch * self.screen_w / self.dpi * math.cos(math.atan(1.0 / self.slope))

    @property
    def tilt(self) -> float:
        """tilt = screenH / (screenW · slope), negated when flipImageX."""
        tilt = self.screen_h / (self.screen_w * self.slope)
        return -tilt if self.flip_image_x else tilt

    @property
    def subp(self) -> float:
        """Width of one subpixel in normalised panel units, 1 / (3 · screenW), negated
        when flipImageX (like ``tilt``)."""
        subp = 1.0 / (3 * self.screen_w)
        return -subp if self.flip_image_x else subp

    @property
    def aspect(self) -> float:
        """Panel width / height."""
        return self.screen_w / self.screen_h

    # ---- constructors ----
    @classmethod
    def portrait_mock(cls) -> Calibration:
        """The calibration of a real Portrait, as used by the mock device.

        Returns
        -------
        Calibration
        """
        return cls(
            pitch=52.5818,
            slope=-7.2032,
            center=0.9016,
            dpi=324.0,
            screen_w=1536,
            screen_h=2048,
            inv_view=True,
            view_cone_deg=40.0,
            flip_image_x=False,
            flip_image_y=False,
            flip_subp=False,
            fringe=0.0,
            vertical_angle_deg=0.0,
            config_version="3.0",
            serial="LKG-PORT-MOCK",
            hwid="LKG-P00655",
        )

    @classmethod
    def from_visual_json(cls, source: str | Path | dict, *, hwid: str = "") -> Calibration:
        """Read a visual.json file (path), JSON text, or the already parsed dict.

        Parameters
        ----------
        source : str, Path or dict
            A path, JSON text (starting with ``{``) or a parsed dict. Numeric entries may
            be ``{"value": x}`` objects (the file format), bare numbers or numeric strings.
        hwid : str
            Identifier to keep when the data carries none.

        Returns
        -------
        Calibration

        Raises
        ------
        ConfigError
            Naming the file and key: unreadable or non-UTF-8 file, over
            :data:`MAX_FILE_BYTES`, invalid or too deeply nested JSON, a missing required
            entry, a value that is not a finite number in range.
        """
        path = None
        if isinstance(source, dict):
            data = source
        else:
            if isinstance(source, Path) or (
                isinstance(source, str) and not source.lstrip().startswith("{")
            ):
                path = Path(source)
                text = _read_text(path)
            else:
                text = source
            data = _parse_json(text, path)
        if not isinstance(data, dict):
            raise ConfigError("expected a JSON object", path=path)
        kwargs: dict[str, Any] = {}
        for key, (name, kind) in _NUMERIC_KEYS.items():
            if key not in data:
                if key in _REQUIRED:
                    raise ConfigError("missing required entry", path=path, field=key)
                continue
            kwargs[name] = _typed(_number(data[key], path, key), kind, path, key)
        for key, name in (("configVersion", "config_version"), ("serial", "serial")):
            if key in data:
                kwargs[name] = str(data[key])[:256]
        kwargs["hwid"] = str(data.get("hwid", hwid) or hwid)[:256]
        kwargs.update(_cells(data, path))
        try:
            return cls(**kwargs)
        except ConfigError as err:
            if path is not None and err.path is None:
                raise err.relabel(path=path) from err
            raise

    def to_visual_json(self) -> dict:
        """The visual.json dict (numbers as ``{"value": x}``, flags as 0 / 1; Gen3 panels
        add ``CellPatternMode`` and ``subpixelCells``).

        Returns
        -------
        dict
            JSON-serialisable; :meth:`from_visual_json` reads it back.
        """
        out: dict[str, Any] = {"configVersion": self.config_version, "serial": self.serial}
        values = asdict(self)
        for key, (name, kind) in _NUMERIC_KEYS.items():
            value = values[name]
            out[key] = {"value": (1.0 if value else 0.0) if kind is bool else value}
        if self.subpixel_cells or self.cell_pattern_mode:
            out["CellPatternMode"] = {"value": self.cell_pattern_mode}
            out["subpixelCells"] = [
                dict(zip(_CELL_KEYS, c, strict=True)) for c in self.subpixel_cells
            ]
        return out

    @classmethod
    def from_service_info(cls, info: dict, *, index: int | None = None) -> Calibration:
        """Calibration of one device in a HoloPlay Service ``info``/``init`` reply.

        ``index`` picks the device whose ``index`` field matches; by default the first one
        whose state is ``"ok"``. ``calibration`` may be a map or a JSON string.

        Parameters
        ----------
        info : dict
            The decoded reply.
        index : int, optional
            The device's ``index``.

        Returns
        -------
        Calibration

        Raises
        ------
        DeviceError
            No (matching, calibrated) device, or a calibration that is not valid (``code`` 4).
        """
        device = service_device(info, index=index)
        calib = device.get("calibration")
        if isinstance(calib, bytes | bytearray):
            calib = calib.decode("utf-8", "replace")
        if isinstance(calib, str):
            try:
                calib = json.loads(calib)
            except json.JSONDecodeError as err:
                raise DeviceError(
                    f"device calibration is not valid JSON: {err.msg}", code=4, transport="service"
                ) from err
        if not isinstance(calib, dict):
            raise DeviceError("device has no calibration", code=4, transport="service")
        try:
            return cls.from_visual_json(calib, hwid=str(device.get("hwid", "") or ""))
        except ConfigError as err:
            raise DeviceError(f"device calibration: {err}", code=4, transport="service") from err

    @classmethod
    def from_hid_pages(cls, pages: bytes | bytearray | Sequence[bytes]) -> Calibration:
        """Calibration from the HID page format.

        ``pages`` is either the stored data (u32 big-endian length + JSON text, possibly
        padded) or a sequence of pages: 64-byte data pages, or whole 68-byte feature
        replies ``[buttons, command, page u16 BE, 64 data bytes]`` (their page numbers
        must run 0, 1, 2, ...).

        Parameters
        ----------
        pages : bytes or sequence of bytes
            As above.

        Returns
        -------
        Calibration

        Raises
        ------
        DeviceError
            Pages out of order or of the wrong size, a length field that does not fit the data,
            or JSON that is not a valid calibration.
        """
        if isinstance(pages, bytes | bytearray | memoryview):
            data = bytes(pages)
        else:
            chunks = []
            for i, page in enumerate(pages):
                page = bytes(page)
                if len(page) == HID_PAGE_SIZE + 4:
                    number = struct.unpack(">H", page[2:4])[0]
                    if number != i:
                        raise DeviceError(
                            f"HID page {i} carries page number {number}", transport="hid"
                        )
                    page = page[4:]
                elif len(page) != HID_PAGE_SIZE:
                    raise DeviceError(
                        f"HID page {i} has {len(page)} bytes, expected "
                        f"{HID_PAGE_SIZE} (or {HID_PAGE_SIZE + 4} with header)",
                        transport="hid",
                    )
                chunks.append(page)
            data = b"".join(chunks)
        if len(data) < 4:
            raise DeviceError("HID calibration data shorter than its length field", transport="hid")
        (length,) = struct.unpack(">I", data[:4])
        if length == 0 or length > len(data) - 4:
            raise DeviceError(
                f"HID calibration says {length} bytes but {len(data) - 4} were read",
                transport="hid",
            )
        try:
            text = data[4 : 4 + length].decode("utf-8")
            return cls.from_visual_json(json.loads(text))
        except (UnicodeDecodeError, json.JSONDecodeError, ConfigError) as err:
            raise DeviceError(f"HID calibration unreadable: {err}", transport="hid") from err

    def to_hid_pages(self) -> list[bytes]:
        """Encode as HID data pages (64 bytes each), the inverse of :meth:`from_hid_pages`.

        Returns
        -------
        list of bytes
            u32 big-endian length + JSON text, zero-padded and cut into 64-byte pages.
        """
        text = json.dumps(self.to_visual_json()).encode("utf-8")
        data = struct.pack(">I", len(text)) + text
        data += b"\x00" * (-len(data) % HID_PAGE_SIZE)
        return [data[i : i + HID_PAGE_SIZE] for i in range(0, len(data), HID_PAGE_SIZE)]

    def replace(self, **changes) -> Calibration:
        """A copy with some fields changed (validated again).

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        Calibration

        Raises
        ------
        ConfigError
            The changed calibration is not valid.
        """
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return Calibration(**values)


def service_device(info: dict, *, index: int | None = None) -> dict:
    """The device map of a service ``info`` reply (see :meth:`Calibration.from_service_info`).

    Parameters
    ----------
    info : dict
        The decoded reply.
    index : int, optional
        The device's ``index``; default: the first one in state ``"ok"`` with a calibration.

    Returns
    -------
    dict

    Raises
    ------
    DeviceError
        No devices, no device with ``index``, or none calibrated (``code`` 4).
    """
    devices = info.get("devices") if isinstance(info, dict) else None
    if not isinstance(devices, list) or not devices:
        raise DeviceError(
            "no Looking Glass connected (the service lists no devices)", code=4, transport="service"
        )
    devices = [d for d in devices if isinstance(d, dict)]
    if index is not None:
        for d in devices:
            if d.get("index") == index:
                return d
        raise DeviceError(f"no device with index {index}", code=4, transport="service")
    for d in devices:
        if d.get("state", "ok") == "ok" and d.get("calibration"):
            return d
    raise DeviceError(
        f"no calibrated Looking Glass connected (device state {[d.get('state') for d in devices]})",
        code=4,
        transport="service",
    )


#: Largest visual.json accepted (real files are about 1 kB).
MAX_FILE_BYTES = 1 << 20
#: Deepest JSON nesting accepted in calibration data.
MAX_JSON_DEPTH = 32
_CELL_KEYS = ("ROffsetX", "ROffsetY", "GOffsetX", "GOffsetY", "BOffsetX", "BOffsetY")


def _read_text(path: Path) -> str:
    """The UTF-8 text of a calibration file, with its size checked first (on the bytes
    read too: a FIFO or a device is refused before any read)."""
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ConfigError(
                f"{size} bytes; a calibration file is at most {MAX_FILE_BYTES} bytes", path=path
            )
        raw = read_limited(path, limit=MAX_FILE_BYTES, what="calibration")
    except FileRefusedError as err:
        raise err.relabel(ConfigError, path=path) from err
    except OSError as err:
        raise ConfigError(f"cannot read calibration: {err.strerror or err}", path=path) from err
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ConfigError(f"not UTF-8 text (byte {err.start})", path=path) from err


def _parse_json(text: str, path: Path | None) -> Any:
    if len(text) > MAX_FILE_BYTES:
        raise ConfigError(f"calibration text over {MAX_FILE_BYTES} bytes", path=path)
    if json_depth(text) > MAX_JSON_DEPTH:
        raise ConfigError(f"JSON nested deeper than {MAX_JSON_DEPTH} levels", path=path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise ConfigError(
            f"not valid JSON ({err.msg} at line {err.lineno})", path=path, line=err.lineno
        ) from err
    except ValueError as err:  # e.g. an integer literal beyond Python's digit limit
        raise ConfigError(f"not usable JSON ({err})", path=path) from err


def _number(raw: Any, path: Path | None, key: str) -> float:
    """A finite float from ``{"value": x}``, a number or a numeric string."""
    if isinstance(raw, dict):
        if "value" not in raw:
            raise ConfigError('expected {"value": number}', path=path, field=key)
        raw = raw["value"]
    if isinstance(raw, str):
        try:
            raw = float(raw)
        except ValueError:
            raise ConfigError(
                f"expected a number, got {raw[:40]!r}", path=path, field=key
            ) from None
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise ConfigError(f"expected a number, got {type(raw).__name__}", path=path, field=key)
    try:
        value = float(raw)
    except OverflowError:
        raise ConfigError("number out of range", path=path, field=key) from None
    if not math.isfinite(value) or abs(value) > 1e9:
        raise ConfigError(f"expected a finite number below 1e9, got {value}", path=path, field=key)
    return value


def _typed(value: float, kind: type, path: Path | None, key: str) -> Any:
    if kind is bool:
        return value >= 0.5
    if kind is int:
        if value != int(value):
            raise ConfigError(f"expected a whole number, got {value}", path=path, field=key)
        return int(value)
    return value


def _cells(data: dict, path: Path | None) -> dict:
    """``cell_pattern_mode`` and ``subpixel_cells`` from visual.json (Gen3 panels)."""
    out: dict[str, Any] = {}
    for key in ("CellPatternMode", "cellPatternMode"):
        if key in data:
            out["cell_pattern_mode"] = _typed(_number(data[key], path, key), int, path, key)
            break
    cells = data.get("subpixelCells")
    if cells is None:
        return out
    if not isinstance(cells, list) or len(cells) > 16:
        raise ConfigError("expected a list of at most 16 cells", path=path, field="subpixelCells")
    parsed = []
    for i, cell in enumerate(cells):
        if not isinstance(cell, dict):
            raise ConfigError(f"cell {i} is not an object", path=path, field="subpixelCells")
        parsed.append(
            tuple(_number(cell.get(k, 0.0), path, f"subpixelCells[{i}].{k}") for k in _CELL_KEYS)
        )
    out["subpixel_cells"] = tuple(parsed)
    return out
