"""Minimal PNG writer/reader: 8- and 16-bit gray/RGB, deterministic bytes.

Pillow cannot write 16-bit RGB PNGs (NRSH writes them for ``bit_depth: 16``), so the PNG
chunks are written here: filter type 0 on every row, no timestamp, so the same image
always gives the same file; the deflate stream comes from zlib or, for ``fast`` writes,
libdeflate (imagecodecs), both standard zlib streams. The reader handles what the writer writes (and
filter types 0–4, non-interlaced), enough for tests and round trips.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import InputFileError, InvalidValue
from hol2lfd_qt.io.atomic import write_bytes
from hol2lfd_qt.io.readfile import read_limited

_SIG = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (
        struct.pack(">I", len(data))
        + kind
        + data
        + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    )


def _crc32(data, crc: int) -> int:
    """CRC-32 of ``data`` continuing ``crc`` (libdeflate's, five times zlib's speed)."""
    import imagecodecs

    return imagecodecs.deflate_crc32(data, crc)


def _zlib(level: int, strategy: int):
    def run(raw) -> list:
        comp = zlib.compressobj(level, zlib.DEFLATED, 15, 8, strategy)
        return [comp.compress(raw), comp.flush()]

    return run


def _imagecodecs(fn_name: str, level: int):
    def run(raw) -> list:
        import imagecodecs

        return [getattr(imagecodecs, fn_name)(raw, level=level)]

    return run


#: Compressors of the IDAT stream (each returns the pieces of a standard zlib stream any
#: PNG reader inflates); benchmarks/bench_png.py measures them. ``libdeflate-N`` and ``zlib-ng-N``
#: come from imagecodecs; ``stored`` is libdeflate's level 0 (stored blocks: no
#: compression, a copy and a checksum).
COMPRESSORS = {
    "zlib-0": _zlib(0, zlib.Z_DEFAULT_STRATEGY),
    "zlib-1-rle": _zlib(1, zlib.Z_RLE),
    "zlib-1": _zlib(1, zlib.Z_DEFAULT_STRATEGY),
    "zlib-6": _zlib(6, zlib.Z_DEFAULT_STRATEGY),
    "stored": _imagecodecs("deflate_encode", 0),
    "libdeflate-1": _imagecodecs("deflate_encode", 1),
    "libdeflate-3": _imagecodecs("deflate_encode", 3),
    "libdeflate-6": _imagecodecs("deflate_encode", 6),
    "zlib-ng-1": _imagecodecs("zlibng_encode", 1),
}
#: What ``fast=True`` uses (the measured fastest, benchmarks/bench_png.py).
FAST_COMPRESSOR = "libdeflate-1"
#: ``auto`` deflates (:data:`FAST_COMPRESSOR`) only where it pays: when a sample of the
#: rows shrinks to at most this fraction; otherwise the rows are stored. A speckled
#: 16-bit reconstruction shrinks to about 0.97 at libdeflate's level 1 for twice the
#: time of the optics; one on a black background to about 0.3 (benchmarks/bench_png.py).
AUTO_STORE_ABOVE = 0.9
#: Every this-many-th scanline is in the sample ``auto`` compresses.
AUTO_SAMPLE_EVERY = 32
#: The choices a user is offered (``--png-compression``): name -> compressor.
PNG_COMPRESSION = {
    "auto": "auto",
    "fast": FAST_COMPRESSOR,
    "none": "stored",
    "small": "libdeflate-6",
}


def auto_compressor(raw: np.ndarray) -> str:
    """The compressor ``auto`` picks for PNG scanlines: :data:`FAST_COMPRESSOR` when a
    sample of the rows (every :data:`AUTO_SAMPLE_EVERY`-th) deflates to at most
    :data:`AUTO_STORE_ABOVE` of its size, else ``stored``.

    The choice depends only on the image, so the same image always gives the same file.

    Parameters
    ----------
    raw : uint8 ndarray (H, 1 + row bytes)
        The scanlines (:func:`scanlines`).

    Returns
    -------
    str
        A key of :data:`COMPRESSORS`.
    """
    sample = np.ascontiguousarray(raw[::AUTO_SAMPLE_EVERY])
    packed = sum(memoryview(d).nbytes for d in COMPRESSORS[FAST_COMPRESSOR](sample))
    return FAST_COMPRESSOR if packed <= AUTO_STORE_ABOVE * sample.nbytes else "stored"


def compressor(name: str):
    """The compressor called ``name`` (a key of :data:`COMPRESSORS`).

    Raises
    ------
    ValueError
        For an unknown name.

    Parameters
    ----------
    name : str
        ``zlib-<level>``, ``libdeflate-<level>``, ``zlib-ng-<level>``, ``stored`` ...

    Returns
    -------
    callable
        raw bytes -> list of buffers of one zlib stream.
    """
    try:
        return COMPRESSORS[name]
    except KeyError:
        raise InvalidValue(
            f"unknown compressor {name!r}; one of {', '.join(COMPRESSORS)}"
        ) from None


def _layout(a: np.ndarray) -> tuple[np.ndarray, int, int]:
    """(2-D or 3-D array, PNG colour type, bit depth) of a uint8/uint16 image."""
    if a.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"PNG needs uint8 or uint16 samples, got {a.dtype}")
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim == 2:
        ctype = 0
    elif a.ndim == 3 and a.shape[2] in (3, 4):
        ctype = 2 if a.shape[2] == 3 else 6
    else:
        raise ValueError(f"PNG needs (H, W), (H, W, 3) or (H, W, 4), got {a.shape}")
    return a, ctype, 8 if a.dtype == np.uint8 else 16


#: Samples per pixel of a PNG colour type (grey, RGB, RGBA).
_CHANNELS = {0: 1, 2: 3, 6: 4}


@dataclass(frozen=True)
class Scanlines:
    """An image already laid out as PNG scanlines (filter byte 0, big-endian samples):
    what :func:`encode_png_parts` compresses, filled in place by a caller that computes
    the samples (the sweep's quantisation writes straight into :attr:`samples`).

    Parameters
    ----------
    raw : uint8 ndarray (H, 1 + W·C·bytes)
        The rows, each after its filter byte.
    width, height : int
        Pixels.
    ctype : int
        PNG colour type (0 grey, 2 RGB, 6 RGBA).
    depth : int
        8 or 16 bits.
    """

    raw: np.ndarray
    width: int
    height: int
    ctype: int
    depth: int

    @classmethod
    def empty(cls, shape: tuple, depth: int) -> Scanlines:
        """Scanlines for an image of ``shape`` (H, W), (H, W, 1), (H, W, 3) or (H, W, 4).

        Parameters
        ----------
        shape : tuple of int
            The image's shape.
        depth : int
            8 or 16.

        Returns
        -------
        Scanlines
            Filter bytes set, samples uninitialised.
        """
        probe = np.empty((1,) * len(shape), np.uint8 if depth == 8 else np.uint16)
        _, ctype, depth = _layout(np.broadcast_to(probe, shape))
        h, w = shape[:2]
        raw = np.empty((h, w * _CHANNELS[ctype] * (depth // 8) + 1), dtype=np.uint8)
        raw[:, 0] = 0
        return cls(raw, w, h, ctype, depth)

    @property
    def samples(self) -> np.ndarray:
        """The samples as a writable (H, W, C) array view (``>u2`` for 16 bits)."""
        dt = ">u2" if self.depth == 16 else np.uint8
        return self.raw[:, 1:].view(dt).reshape(self.height, self.width, _CHANNELS[self.ctype])


def scanlines(array: np.ndarray) -> np.ndarray:
    """The PNG scanlines of an image: each row big-endian samples after filter byte 0.

    Parameters
    ----------
    array : uint8 or uint16 ndarray (H, W), (H, W, 1), (H, W, 3) or (H, W, 4)

    Returns
    -------
    uint8 ndarray (H, 1 + W·C·bytes)
        One contiguous buffer (the input is copied once, byte-swapped for 16 bits).
    """
    return _as_scanlines(array).raw


def _as_scanlines(array) -> Scanlines:
    if isinstance(array, Scanlines):
        return array
    a, _, depth = _layout(np.asarray(array))
    lines = Scanlines.empty(a.shape, depth)
    lines.samples[...] = a.reshape(lines.samples.shape)
    return lines


def encode_png(
    array: np.ndarray,
    *,
    text: dict | None = None,
    level: int = 6,
    fast: bool = False,
    compress: str | None = None,
) -> bytes:
    """PNG bytes of an 8- or 16-bit gray/RGB(A) image (filter 0, no timestamp).

    Parameters
    ----------
    array : uint8 or uint16 ndarray (H, W), (H, W, 3) or (H, W, 4)
    text : dict or None
        tEXt chunks (latin-1 keys and values).
    level : int
        zlib level when neither ``fast`` nor ``compress`` is given.
    fast : bool
        Use :data:`FAST_COMPRESSOR` (speckled reconstructions barely compress at any
        level; still a standard PNG).
    compress : str or None
        A :data:`COMPRESSORS` name, or ``"auto"`` (:func:`auto_compressor`); overrides
        ``fast`` and ``level``.

    Returns
    -------
    bytes
        The same image always gives the same bytes (for one compressor).

    Raises
    ------
    ValueError
        For another dtype or shape.
    """
    return b"".join(encode_png_parts(array, text=text, level=level, fast=fast, compress=compress))


def encode_png_parts(
    array: np.ndarray,
    *,
    text: dict | None = None,
    level: int = 6,
    fast: bool = False,
    compress: str | None = None,
) -> list:
    """The bytes of :func:`encode_png` as a list of buffers to write one after the other
    (no copy of the compressed stream is made to join them; the writer pool uses it).

    Parameters
    ----------
    array : uint8 or uint16 ndarray (H, W[, 3|4]), or Scanlines
        The image (Scanlines: already laid out, compressed without a copy).
    text : dict or None
        ``tEXt`` chunks.
    level : int
        zlib level when no compressor is named.
    fast : bool
        Use :data:`FAST_COMPRESSOR`.
    compress : str or None
        A key of :data:`COMPRESSORS`, or ``"auto"``.

    Returns
    -------
    list of bytes-like
        The PNG file's bytes, in order.

    Raises
    ------
    ValueError
        For another dtype or shape.
    """
    lines = _as_scanlines(array)
    w, h, depth, ctype = lines.width, lines.height, lines.depth, lines.ctype
    raw = lines.raw
    del lines
    parts = [_SIG, _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, ctype, 0, 0, 0))]
    for k, v in (text or {}).items():
        parts.append(_chunk(b"tEXt", f"{k}".encode("latin-1") + b"\0" + f"{v}".encode("latin-1")))
    if compress is None:
        compress = FAST_COMPRESSOR if fast else None
    if compress == "auto":
        compress = auto_compressor(raw)
    data = compressor(compress)(raw) if compress else _zlib(level, zlib.Z_DEFAULT_STRATEGY)(raw)
    del raw
    size = sum(memoryview(d).nbytes for d in data)
    crc = zlib.crc32(b"IDAT")
    for d in data:
        crc = _crc32(d, crc)
    parts += [struct.pack(">I", size), b"IDAT", *data, struct.pack(">I", crc & 0xFFFFFFFF)]
    parts.append(_chunk(b"IEND", b""))
    return parts


def write_png(
    path: str | Path,
    array: np.ndarray,
    *,
    text: dict | None = None,
    fast: bool = False,
    compress: str | None = None,
) -> Path:
    """Write ``array`` as a PNG at ``path`` atomically (temp file + rename).

    Parameters
    ----------
    path : str or Path
    array, text, fast, compress
        As :func:`encode_png`.

    Returns
    -------
    Path
    """
    return write_bytes(path, encode_png(array, text=text, fast=fast, compress=compress))


def read_png(path: str | Path) -> np.ndarray:
    """Read a non-interlaced 8/16-bit gray/RGB(A) PNG (filters 0–4).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    uint8 or uint16 ndarray (H, W) or (H, W, C)

    Raises
    ------
    ValueError
        When the file is not a PNG or is interlaced.
    """
    data = read_limited(path, limit=None, what="PNG file")
    if data[:8] != _SIG:
        raise InputFileError("not a PNG file", path=path)
    pos, idat, hdr = 8, [], None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    w, h, depth, ctype, _, _, interlace = hdr
    if interlace:
        raise InputFileError("interlaced PNG not supported", path=path)
    ch = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    bpp = ch * depth // 8
    stride = w * bpp
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), dtype=np.uint8).reshape(h, stride + 1)
    out = np.zeros((h, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int32)
    for r in range(h):
        f, line = raw[r, 0], raw[r, 1:].astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 0xFF
        else:
            cur = np.zeros(stride, dtype=np.int32)
            for i in range(stride):
                a = cur[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                if f == 1:
                    pred = a
                elif f == 3:
                    pred = (a + b) // 2
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[i] = (line[i] + pred) & 0xFF
        out[r] = cur
        prev = cur
    if depth == 16:
        img = out.view(">u2").astype(np.uint16).reshape(h, w, ch)
    else:
        img = out.reshape(h, w, ch)
    return img[:, :, 0] if ch == 1 else img
