"""The display interface every Looking Glass transport implements.

A transport (``service``, ``bridge``, ``window``, ``file``; opened by
:func:`hol2lfd_qt.lgp.factory.open_display`) is a :class:`Display`: it has ``transport``
(its name), ``info() -> DisplayInfo``, ``show(quilt, layout=None)`` (``quilt`` a file path
or a uint8 (H, W, 3) array), ``hide()`` and ``close()``, and is a context manager.
Failures raise :class:`~hol2lfd_qt.errors.DeviceError` with ``transport`` and, for
replies carrying an error, ``code``. See docs/looking_glass.md, "Transports".

This module imports no transport; the transports import it (no import circle).
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from hol2lfd_qt.errors import ParameterError
from hol2lfd_qt.io.png import encode_png as encode_png_fast
from hol2lfd_qt.lgp.calibration import Calibration
from hol2lfd_qt.lgp.models import get_model
from hol2lfd_qt.quilt.io import load_quilt, quilt_layout_of
from hol2lfd_qt.quilt.layout import QuiltLayout


@dataclass(frozen=True)
class DisplayInfo:
    """What a transport knows about the display it drives.

    Parameters
    ----------
    transport : str
        ``service``, ``bridge``, ``window`` or ``file``.
    name : str
        The hardware version the service reports (``portrait``, ``go``).
    calibration : Calibration or None
        ``None`` when the transport cannot tell (the file transport without one).
    default_layout : QuiltLayout or None
        The display's default quilt, else the recognised model's.
    hwid, index, state, version, address : str, int, str, str, str
        As the service reports them.
    model : str
        Catalogue key of the recognised model (``go``), ``""`` when unknown.
    extra : dict
        Transport-specific details.
    """

    transport: str
    name: str = ""
    calibration: Calibration | None = None
    default_layout: QuiltLayout | None = None
    hwid: str = ""
    index: int = 0
    state: str = "ok"
    version: str = ""
    address: str = ""
    model: str = ""
    extra: dict = field(default_factory=dict, compare=False)

    def summary(self) -> str:
        """One line: model, serial, panel, view cone, default quilt, transport.

        Returns
        -------
        str
        """

        parts = [f"{get_model(self.model).name} ({self.model})" if self.model else self.name]
        parts[0] = parts[0] or "unknown model"
        if self.hwid:
            parts.append(self.hwid)
        cal = self.calibration
        if cal is not None:
            parts.append(
                f"panel {cal.screen_w} × {cal.screen_h} px at {cal.dpi:g} dpi, "
                f"view cone {cal.view_cone_deg:g}°"
            )
        lay = self.default_layout
        if lay is not None:
            parts.append(
                f"default quilt {lay.cols} × {lay.rows} in {lay.width} × {lay.height}, "
                f"aspect {lay.aspect:.4g}"
            )
        parts.append(f"via {self.transport} {self.address}".rstrip())
        return " · ".join(parts)


@runtime_checkable
class Display(Protocol):
    """The interface every transport implements."""

    transport: str

    def info(self) -> DisplayInfo:
        """What the transport knows about its display.

        Returns
        -------
        DisplayInfo

        Raises
        ------
        DeviceError
            The display cannot be reached or reports no device.
        """
        ...

    def show(self, quilt: str | Path | np.ndarray, layout: QuiltLayout | None = None) -> Any:
        """Show a quilt on the display.

        Parameters
        ----------
        quilt : str, Path or numpy.ndarray
            A quilt file, or a uint8 (H, W, 3) array (row 0 at the top).
        layout : QuiltLayout, optional
            The quilt's layout; default: read from the file, or the Portrait's for a
            3360 x 3360 array.

        Returns
        -------
        Any
            Transport-specific (a reply, the path written, ...).

        Raises
        ------
        DeviceError
            The transport fails.
        ParameterError
            A quilt that is not a uint8 (H, W, 3) array or a readable file, or whose layout is
            unknown.
        """
        ...

    def hide(self) -> None:
        """Stop showing the quilt (where the transport can)."""
        ...

    def close(self) -> None:
        """Release the transport's resources; the display is unusable afterwards."""
        ...


class BaseDisplay:
    """Context-manager plumbing shared by the transports."""

    transport = "?"

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:  # pragma: no cover - overridden
        """Release the transport's resources (nothing by default)."""
        pass


@dataclass(frozen=True)
class PreparedQuilt:
    """A quilt ready to send: its encoded file bytes, its layout, its path if any."""

    data: bytes
    layout: QuiltLayout
    path: Path | None
    array: np.ndarray | None = None


def encode_png(quilt: np.ndarray, *, compress_level: int = 1) -> bytes:
    """PNG file bytes of a uint8 (H, W, 3) array (fast compression).

    Parameters
    ----------
    quilt : numpy.ndarray
        uint8 (H, W, 3).
    compress_level : int
        zlib level 0..9.

    Returns
    -------
    bytes
    """
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(quilt), mode="RGB").save(
        buf, format="PNG", compress_level=compress_level
    )
    return buf.getvalue()


#: How an array is encoded for a service: Pillow's PNG at zlib level 1 (the default, as
#: before), libdeflate level 1 or stored (no compression) PNG from :mod:`hol2lfd_qt.io.png`,
#: or an uncompressed 24-bit BMP (the raw pixels, which the service also reads).
ENCODINGS = ("png", "libdeflate-1", "stored", "bmp")


def encode_bmp(quilt: np.ndarray) -> bytes:
    """An uncompressed 24-bit BMP of a uint8 (H, W, 3) array: the pixels as they are
    (rows bottom-up, BGR, each row padded to 4 bytes), after a 54-byte header.

    Parameters
    ----------
    quilt : numpy.ndarray
        uint8 (H, W, 3), row 0 at the top.

    Returns
    -------
    bytes
    """
    import struct

    h, w, _ = quilt.shape
    pad = (-3 * w) % 4
    rows = np.zeros((h, 3 * w + pad), np.uint8)
    rows[:, : 3 * w] = quilt[::-1, :, ::-1].reshape(h, 3 * w)
    size = rows.size
    header = b"BM" + struct.pack("<IHHI", 54 + size, 0, 0, 54)
    header += struct.pack("<IiiHHIIiiII", 40, w, h, 1, 24, 0, size, 2835, 2835, 0, 0)
    return header + rows.tobytes()


def encode_quilt(quilt: np.ndarray, encoding: str = "png") -> bytes:
    """Image file bytes of a uint8 (H, W, 3) array in one of :data:`ENCODINGS`.

    Parameters
    ----------
    quilt : numpy.ndarray
        uint8 (H, W, 3).
    encoding : str
        ``png`` (Pillow, zlib level 1), ``libdeflate-1``, ``stored`` or ``bmp``.

    Returns
    -------
    bytes

    Raises
    ------
    ParameterError
        An unknown encoding.
    """
    if encoding == "png":
        return encode_png(quilt)
    if encoding == "bmp":
        return encode_bmp(quilt)
    if encoding in ("libdeflate-1", "stored"):
        return encode_png_fast(np.ascontiguousarray(quilt), compress=encoding)
    raise ParameterError(f"expected one of {ENCODINGS}, got {encoding!r}", field="encoding")


def prepare_quilt(
    quilt: str | Path | np.ndarray,
    layout: QuiltLayout | None = None,
    *,
    need_bytes: bool = True,
    need_array: bool = False,
    encoding: str = "png",
) -> PreparedQuilt:
    """Resolve a quilt argument into bytes + layout.

    A path is sent as its exact file bytes; its layout is ``layout`` if given, else read
    from the file (text chunk, sidecar or ``_qs`` name). An array needs ``layout``, unless
    it has the Portrait's default 3360 × 3360 size.

    Parameters
    ----------
    quilt : str, Path or numpy.ndarray
        A quilt file, or a uint8 (H, W, 3) array (row 0 at the top).
    layout : QuiltLayout, optional
        The quilt's layout; default: read from the file, or the Portrait's for a
        3360 x 3360 array.
    need_bytes : bool
        Fill ``data`` (the file's bytes, or the array as PNG); else ``data`` is empty.
    need_array : bool
        For a file, also decode its pixels into ``array``.
    encoding : str
        How an array becomes bytes (:data:`ENCODINGS`; a file is sent as it is).

    Returns
    -------
    PreparedQuilt

    Raises
    ------
    ParameterError
        A missing file, an array that is not uint8 (H, W, 3), a layout that cannot be found,
        or one that does not match the array's size.
    """
    if isinstance(quilt, str | Path):
        path = Path(quilt)
        if not path.is_file():
            raise ParameterError(f"{path}: no such quilt file", field="quilt")
        array = None
        if need_array:
            array, found, _ = load_quilt(path)
            layout = layout or found
        elif layout is None:
            layout = quilt_layout_of(path)[0]
        data = path.read_bytes() if need_bytes else b""
        return PreparedQuilt(data, layout, path, array)
    array = np.asarray(quilt)
    if array.dtype != np.uint8 or array.ndim != 3 or array.shape[2] != 3:
        raise ParameterError(
            f"expected a uint8 (H, W, 3) quilt, got {array.dtype} {array.shape}", field="quilt"
        )
    if layout is None:
        if array.shape[:2] == (3360, 3360):
            layout = QuiltLayout.portrait()
        else:
            raise ParameterError("a quilt array needs its layout", field="layout")
    if array.shape[:2] != (layout.height, layout.width):
        raise ParameterError(
            f"quilt is {array.shape[1]}×{array.shape[0]}, layout says "
            f"{layout.width}×{layout.height}",
            field="layout",
        )
    data = encode_quilt(array, encoding) if need_bytes else b""
    return PreparedQuilt(data, layout, None, array)
