"""Save and load quilts: PNG (or JPEG) with the parameters in PNG text chunks and in a
JSON sidecar ``<file>.json``; every write is atomic (temp file + rename).

The sidecar also carries the keys Looking Glass Go (and Looking Glass Studio before it)
reads beside an image (docs/looking_glass.md, "Looking Glass Go without a computer"):
``mediaType``, ``quilt_settings`` (``viewX``, ``viewY``, ``viewTotal``, ``aspect``,
``invertViews``), ``focus``, ``zoom`` and ``duration``. A sidecar with only those keys (as
those tools write it) is read too.

Everything read from a file is checked before use (docs/looking_glass.md, "Replies and
their limits"): text chunk and sidecar at most :data:`MAX_RECORD_BYTES`, UTF-8, JSON
nested at most :data:`MAX_JSON_DEPTH` deep, no ``NaN``/``Infinity``, whole numbers in
range; the image size is checked from the header before any pixel is decoded. A file that
fails is a :class:`~hol2lfd_qt.errors.ParameterError` naming the file and the field.

Both formats also carry the parameters Looking Glass apps read from image metadata: a
JSON object in the EXIF UserComment (``LKGNumViews``, ``LKGRows``, ``LKGColumns``,
``LKGAspect``, ``LKGType``; :func:`lkg_metadata`).
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import FileRefusedError, ParameterError
from hol2lfd_qt.io.atomic import atomic_path
from hol2lfd_qt.io.jsontext import json_depth
from hol2lfd_qt.io.readfile import read_limited, require_regular
from hol2lfd_qt.quilt.layout import MAX_SIDE, QuiltLayout
from hol2lfd_qt.quilt.naming import parse_quilt_filename

#: PNG text chunk (iTXt) holding ``{"format", "layout", "metadata"}`` as JSON.
TEXT_KEY = "hol2lfd:quilt"
FORMAT = "hol2lfd-quilt/1"
_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG"}
#: Largest text chunk or sidecar read (bytes); Pillow's own text-chunk limit is the same.
MAX_RECORD_BYTES = 1 << 20
#: Deepest JSON nesting accepted in a text chunk or sidecar.
MAX_JSON_DEPTH = 32
#: Largest quilt decoded (pixels; 450 MB of RGB), below Pillow's decompression-bomb
#: limit (twice ``Image.MAX_IMAGE_PIXELS``); its warning below that is this limit's job.
MAX_PIXELS = 150_000_000


def sidecar_path(path: str | Path) -> Path:
    """The sidecar of a quilt file.

    Parameters
    ----------
    path : str or Path
        The quilt (``a_qs8x6a0.75.png``).

    Returns
    -------
    Path
        ``<file>.json`` beside it (``a_qs8x6a0.75.png.json``), the name Looking Glass Go
        looks for.
    """
    path = Path(path)
    return path.with_name(path.name + ".json")


def go_settings(
    layout: QuiltLayout, *, focus: float = 0.0, zoom: float = 1.0, duration_s: float = 10.0
) -> dict:
    """The sidecar keys Looking Glass Go reads for a quilt image.

    Parameters
    ----------
    layout : QuiltLayout
        Gives ``viewX`` (columns), ``viewY`` (rows), ``viewTotal`` and ``aspect`` (the
        shown width / height of a view).
    focus : float
        Focus offset; 0 is the centre of the volume.
    zoom : float
        1 shows the quilt unscaled.
    duration_s : float
        Seconds the Go shows it before the next playlist entry.

    Returns
    -------
    dict
        ``{"mediaType", "quilt_settings", "focus", "zoom", "duration"}``.
    """
    for name, value in (("focus", focus), ("zoom", zoom), ("duration", duration_s)):
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise ParameterError(f"expected a finite number, got {value!r:.40}", field=name)
    if zoom <= 0 or duration_s <= 0:
        raise ParameterError("zoom and duration must be positive", field="zoom/duration")
    return {
        "mediaType": "quilt",
        "quilt_settings": {
            "viewX": layout.cols,
            "viewY": layout.rows,
            "viewTotal": layout.n_views,
            "aspect": round(layout.aspect, 6),
            "invertViews": False,
        },
        "focus": float(focus),
        "zoom": float(zoom),
        "duration": float(duration_s),
    }


def save_quilt(
    path: str | Path,
    quilt: np.ndarray,
    layout: QuiltLayout,
    metadata: dict | None = None,
    *,
    jpeg_quality: int = 95,
    go: dict | None = None,
) -> Path:
    """Write ``quilt`` to ``path`` (.png or .jpg) and its sidecar, atomically.

    The layout and ``metadata`` go into a PNG iTXt chunk ``hol2lfd:quilt`` (PNG only) and
    into ``<path>.json``, which also holds the Looking Glass Go keys (:func:`go_settings`).
    Use :func:`hol2lfd_qt.quilt.quilt_filename` to build a player-friendly name.

    Parameters
    ----------
    path : str or Path
        Output file, ``.png``, ``.jpg`` or ``.jpeg``.
    quilt : numpy.ndarray
        uint8 (height, width, 3) image of ``layout``'s size.
    layout : QuiltLayout
        The quilt's layout.
    metadata : dict, optional
        Any JSON-serialisable map (source hologram, angles, ...).
    jpeg_quality : int
        JPEG quality 1-95 (JPEG only).
    go : dict, optional
        Keyword arguments of :func:`go_settings` (``focus``, ``zoom``, ``duration_s``).

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ParameterError
        Unknown suffix, wrong array shape or dtype, metadata not JSON-serialisable.
    """
    path = Path(path)
    fmt = _FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ParameterError(f"{path}: expected a .png or .jpg file name", field="path")
    quilt = np.asarray(quilt)
    if quilt.dtype != np.uint8 or quilt.shape != (layout.height, layout.width, 3):
        raise ParameterError(
            f"expected uint8 ({layout.height}, {layout.width}, 3), got {quilt.dtype} {quilt.shape}",
            field="quilt",
        )
    record = {"format": FORMAT, "layout": layout.to_dict(), "metadata": dict(metadata or {})}
    try:
        text = json.dumps(
            {**record, **go_settings(layout, **(go or {}))},
            indent=2,
            sort_keys=True,
            allow_nan=False,
        )
    except (TypeError, ValueError) as err:
        raise ParameterError(f"metadata is not JSON-serialisable: {err}", field="metadata") from err
    from PIL import Image, PngImagePlugin

    image = Image.fromarray(quilt, mode="RGB")
    exif = lkg_exif(layout)
    with atomic_path(path) as tmp_img, atomic_path(sidecar_path(path)) as tmp_json:
        if fmt == "PNG":
            info = PngImagePlugin.PngInfo()
            info.add_itxt(TEXT_KEY, json.dumps(record, sort_keys=True), zip=True)
            info.add_text("Software", "hol2lfd_qt")
            image.save(tmp_img, format="PNG", pnginfo=info, compress_level=6, exif=exif)
        else:
            image.save(tmp_img, format="JPEG", quality=jpeg_quality, subsampling=0, exif=exif)
        tmp_json.write_text(text + "\n", encoding="utf-8")
    return path


def lkg_metadata(layout: QuiltLayout, kind: str = "Image") -> dict:
    """The quilt parameters Looking Glass apps read from an image's EXIF UserComment.

    Parameters
    ----------
    layout : QuiltLayout
    kind : {"Image", "Video"}

    Returns
    -------
    dict
        ``LKGNumViews``, ``LKGRows``, ``LKGColumns``, ``LKGAspect`` (rounded to two
        decimals) and ``LKGType``.
    """
    return {
        "LKGNumViews": layout.n_views,
        "LKGRows": layout.rows,
        "LKGColumns": layout.cols,
        "LKGAspect": round(float(layout.aspect), 2),
        "LKGType": kind,
    }


#: EXIF tags: the Exif IFD pointer (in IFD0) and UserComment (in the Exif IFD).
EXIF_IFD, USER_COMMENT = 0x8769, 0x9286


def lkg_exif(layout: QuiltLayout) -> bytes:
    """An EXIF block (``Exif\\0\\0`` + big-endian TIFF) whose UserComment (type
    UNDEFINED, character code ``ASCII``) is :func:`lkg_metadata` as JSON: IFD0 holds only
    the Exif IFD pointer, the Exif IFD only the comment.

    Parameters
    ----------
    layout : QuiltLayout

    Returns
    -------
    bytes
        What Pillow's ``save(..., exif=)`` takes for PNG (eXIf) and JPEG (APP1).
    """
    import struct

    text = json.dumps(lkg_metadata(layout), separators=(",", ":")).encode("ascii")
    comment = b"ASCII\x00\x00\x00" + text
    ifd0, exif_ifd = 8, 8 + 2 + 12 + 4
    data_at = exif_ifd + 2 + 12 + 4
    tiff = b"MM\x00\x2a" + struct.pack(">I", ifd0)
    tiff += struct.pack(">HHHII", 1, EXIF_IFD, 4, 1, exif_ifd) + b"\x00" * 4
    tiff += struct.pack(">HHHII", 1, USER_COMMENT, 7, len(comment), data_at) + b"\x00" * 4
    return b"Exif\x00\x00" + tiff + comment


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def parse_record(raw: str | bytes, where: Path, field: str) -> dict:
    """Parse the JSON of a text chunk or sidecar, checked (size, UTF-8, depth, finiteness).

    Parameters
    ----------
    raw : str or bytes
        The chunk's text or the sidecar's bytes.
    where : Path
        The file, for the error message.
    field : str
        ``metadata`` (text chunk) or ``sidecar``.

    Returns
    -------
    dict

    Raises
    ------
    ParameterError
        Naming the file and what is wrong.
    """
    if len(raw) > MAX_RECORD_BYTES:
        raise ParameterError(
            f"{where}: quilt parameters are {len(raw)} bytes, more than {MAX_RECORD_BYTES}",
            field=field,
        )
    if isinstance(raw, bytes):
        try:
            raw = raw.decode("utf-8")
        except UnicodeDecodeError as err:
            raise ParameterError(
                f"{where}: not UTF-8 text (byte {err.start} is 0x{raw[err.start]:02x})",
                field=field,
            ) from err
    if json_depth(raw) > MAX_JSON_DEPTH:
        raise ParameterError(
            f"{where}: quilt parameters nested deeper than {MAX_JSON_DEPTH} levels", field=field
        )
    try:
        record = json.loads(raw, parse_constant=_no_constant)
    except json.JSONDecodeError as err:
        raise ParameterError(
            f"{where}: quilt parameters are not valid JSON ({err.msg})", field=field
        ) from err
    except (ValueError, RecursionError) as err:  # Infinity/NaN, integers beyond the limit
        raise ParameterError(f"{where}: quilt parameters unusable: {err}", field=field) from err
    if not isinstance(record, dict):
        raise ParameterError(f"{where}: quilt parameters are not a JSON object", field=field)
    return record


def _record_from(path: Path, image) -> dict | None:
    """The parameter record from the text chunk (read before the pixels), else the sidecar."""
    raw = image.info.get(TEXT_KEY) if image.format == "PNG" else None
    if raw is not None:
        record = parse_record(str(raw), path, "metadata")
    else:
        side = sidecar_path(path)
        if not side.exists():
            return None
        try:
            if side.stat().st_size > MAX_RECORD_BYTES:
                raise ParameterError(
                    f"{side}: {side.stat().st_size} bytes, a sidecar is at most {MAX_RECORD_BYTES}",
                    field="sidecar",
                )
            data = read_limited(side, limit=MAX_RECORD_BYTES, what="sidecar")
        except FileRefusedError as err:  # a FIFO, a device, a directory; grown past the limit
            raise ParameterError(f"{side}: {err.reason}", field="sidecar") from err
        except OSError as err:
            raise ParameterError(f"{side}: cannot read: {err}", field="sidecar") from err
        record = parse_record(data, side, "sidecar")
        if "layout" not in record and isinstance(record.get("quilt_settings"), dict):
            return {"go": record["quilt_settings"], "metadata": {}}
    if "layout" not in record:
        raise ParameterError(f"{path}: quilt parameters lack a layout", field="layout")
    if not isinstance(record.get("metadata", {}), dict):
        raise ParameterError(f"{path}: quilt metadata is not a JSON object", field="metadata")
    return record


def _go_layout(path: Path, settings: dict, width: int, height: int) -> QuiltLayout:
    """Layout from a Looking Glass Go / Studio sidecar's ``quilt_settings`` (or a text
    chunk's ``go`` record): an object of whole numbers ``viewX``, ``viewY`` and a number
    ``aspect``."""
    if not isinstance(settings, dict):
        raise ParameterError(
            f"{path}: quilt_settings must be a JSON object, got {type(settings).__name__} "
            f"{settings!r:.40}",
            field="quilt_settings",
        )
    values = {}
    for key, name in (("viewX", "cols"), ("viewY", "rows")):
        raw = settings.get(key)
        if isinstance(raw, bool) or not isinstance(raw, int) or not 1 <= raw <= 1000:
            raise ParameterError(
                f"{path}: sidecar quilt_settings.{key} must be a whole number 1..1000, "
                f"got {raw!r:.40}",
                field=f"quilt_settings.{key}",
            )
        values[name] = raw
    aspect = settings.get("aspect")
    if aspect is not None and (
        isinstance(aspect, bool)
        or not isinstance(aspect, int | float)
        or not math.isfinite(aspect)
        or not 0 < aspect <= 100
    ):
        raise ParameterError(
            f"{path}: quilt_settings.aspect must be a number in (0, 100], got {aspect!r:.40}",
            field="quilt_settings.aspect",
        )
    try:
        return QuiltLayout(
            values["cols"], values["rows"], width, height, quilt_aspect=aspect, partial=True
        )
    except ParameterError as err:
        raise ParameterError(f"{path}: sidecar quilt_settings: {err}", field=err.field) from err


def _layout_from(
    path: Path, record: dict | None, width: int, height: int
) -> tuple[QuiltLayout, dict]:
    if record is not None and "go" in record:
        layout = _go_layout(path, record["go"], width, height)
        metadata = {}
    elif record is not None:
        try:
            layout = QuiltLayout.from_dict(record["layout"])
        except ParameterError as err:
            raise ParameterError(
                f"{path}: quilt parameters, layout.{err.field}: {err}", field=err.field
            ) from err
        metadata = record.get("metadata") or {}
    else:
        try:
            name = parse_quilt_filename(path)
        except ParameterError as err:
            raise ParameterError(
                f"{path}: no quilt parameters (no text chunk, no sidecar) "
                "and the name has no _qs<cols>x<rows>a<aspect> suffix",
                field="layout",
            ) from err
        layout = QuiltLayout(
            name.cols, name.rows, width, height, quilt_aspect=name.aspect, partial=True
        )
        metadata = {}
    if (layout.width, layout.height) != (width, height):
        raise ParameterError(
            f"{path}: image is {width}×{height} but its parameters say "
            f"{layout.width}×{layout.height}",
            field="layout",
        )
    return layout, metadata


def _open(path: Path):
    """Open the image (header only) and check its claimed size before any decoding."""
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image = Image.open(require_regular(path, what="quilt"))
    except FileNotFoundError as err:
        raise ParameterError(f"{path}: no such file", field="path") from err
    except FileRefusedError as err:  # a FIFO would block Pillow, a device read for ever
        raise ParameterError(f"{path}: {err.reason}", field="path") from err
    except Image.DecompressionBombError as err:
        raise ParameterError(
            f"{path}: the image claims more pixels than is safe to decode ({err})",
            field="path",
        ) from err
    except ValueError as err:  # Pillow's text-chunk limit ("Decompressed Data Too Large")
        raise ParameterError(
            f"{path}: a PNG text chunk is too large to read ({err})", field="metadata"
        ) from err
    except (UnidentifiedImageError, OSError, SyntaxError) as err:
        raise ParameterError(f"{path}: not a readable image ({err})", field="path") from err
    width, height = image.size
    if max(width, height) > MAX_SIDE or width * height > MAX_PIXELS:
        image.close()
        raise ParameterError(
            f"{path}: the image claims {width}×{height} pixels; quilts are at most "
            f"{MAX_SIDE} px a side and {MAX_PIXELS} pixels",
            field="path",
        )
    return image


def quilt_layout_of(path: str | Path) -> tuple[QuiltLayout, dict]:
    """Layout and metadata of a quilt file without decoding its pixels.

    Parameters
    ----------
    path : str or Path
        The quilt (see :func:`load_quilt` for where the layout comes from).

    Returns
    -------
    (QuiltLayout, dict)
        The layout and the metadata map.

    Raises
    ------
    ParameterError
        Unreadable image, unsafe size, or parameters that fail the checks.
    """
    path = Path(path)
    with _open(path) as image:
        return _layout_from(path, _record_from(path, image), *image.size)


def load_quilt(path: str | Path) -> tuple[np.ndarray, QuiltLayout, dict]:
    """Read a quilt and its parameters.

    The layout comes from the PNG text chunk, else the sidecar (ours, or a Looking Glass
    Go/Studio one with ``quilt_settings``), else the file name's
    ``_qs<cols>x<rows>a<aspect>`` suffix with the tile size from the image size.

    Parameters
    ----------
    path : str or Path
        PNG or JPEG quilt.

    Returns
    -------
    (quilt, layout, metadata)
        uint8 (H, W, 3) array, :class:`QuiltLayout`, metadata dict (empty when unknown).

    Raises
    ------
    ParameterError
        Unreadable or truncated image, unsafe size, or parameters that fail the checks.
    """
    path = Path(path)
    with _open(path) as image:
        record = _record_from(path, image)
        layout, metadata = _layout_from(path, record, *image.size)
        try:
            quilt = np.asarray(image.convert("RGB"), dtype=np.uint8)
        except (OSError, ValueError, SyntaxError) as err:
            raise ParameterError(f"{path}: not a readable image ({err})", field="path") from err
    return quilt, layout, metadata
