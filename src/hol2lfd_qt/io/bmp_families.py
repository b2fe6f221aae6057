"""The BMP hologram families of the JPEG Pleno database (docs/user_guide.md, "Hologram files and families").

* **b<>com 8-bit** (tag ``bcom8``): a pair ``*ampli*.bmp`` / ``*phase*.bmp``;
  X = (ampli / 255) exp(i 2 pi phase / 255), one channel per colour plane (RGB BMPs give
  three).
* **WUT display, off-axis** (tag ``wut_disp``): one mono ``.bmp``, or three with ``_R``,
  ``_G``, ``_B`` in their names (read in that order); X = the raw 0..255 values, real.

8-bit palette BMPs give their palette indices (what MATLAB's ``imread`` returns), grey and
RGB ones their values. Every failure is one :class:`~hol2lfd_qt.errors.HologramFileError`
naming the file.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io import exr

_WUT_RE = re.compile(r"_([RGB])(?=[._-]|$)")


def _bmp_size(path: Path) -> tuple[int, int, int]:
    """(H, W, channels) from the BMP header, without decoding the pixels."""
    from PIL import Image, UnidentifiedImageError

    if not path.is_file():
        raise HologramFileError(f"{path}: file not found", path)
    old = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = None  # sizes are checked against memory before decoding
    try:
        with Image.open(path) as im:
            if im.format != "BMP":
                raise HologramFileError(f"{path}: not a BMP file ({im.format})", path)
            w, h = im.size
            nch = 3 if im.mode in ("RGB", "RGBA") else 1
            if im.mode not in ("L", "P", "1", "RGB", "RGBA", "I;16", "I"):
                raise HologramFileError(f"{path}: unsupported BMP pixel mode {im.mode}", path)
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as err:
        raise HologramFileError(f"{path}: not a readable BMP file ({err})", path) from None
    finally:
        Image.MAX_IMAGE_PIXELS = old
    return h, w, nch


def _read_bmp(path: Path) -> np.ndarray:
    """The pixels of a BMP as (H, W) or (H, W, 3) numbers (indices for palette images)."""
    from PIL import Image, UnidentifiedImageError

    h, w, nch = _bmp_size(path)
    need = h * w * nch * 9
    if need > exr.available_memory_bytes():
        raise HologramFileError(
            f"{path}: the header claims {w}x{h} pixels; reading needs {need / 2**30:.1f} GiB",
            path,
        )
    old = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = None  # the memory check above stands in for Pillow's bomb guard
    try:
        with Image.open(path) as im:
            if im.mode == "RGBA":
                im = im.convert("RGB")
            elif im.mode == "1":
                im = im.convert("L")
            arr = np.asarray(im)
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as err:
        raise HologramFileError(f"{path}: cannot decode the BMP ({err})", path) from None
    finally:
        Image.MAX_IMAGE_PIXELS = old
    if arr.shape[:2] != (h, w):
        raise HologramFileError(f"{path}: decoded {arr.shape[:2]}, header says {(h, w)}", path)
    return arr


def is_bcom8_pair(a: Path, b: Path) -> bool:
    """``a`` and ``b`` are an ``*ampli*`` / ``*phase*`` BMP pair (either order).

    Parameters
    ----------
    a, b : Path

    Returns
    -------
    bool
    """
    names = sorted((Path(a).name.lower(), Path(b).name.lower()))
    bmp = all(n.endswith(".bmp") for n in names)
    return bmp and "ampli" in names[0] and "phase" in names[1]


def bcom8_partner(path: Path) -> Path | None:
    """The ``phase`` file beside an ``ampli`` BMP (or the reverse), if it exists.

    Parameters
    ----------
    path : Path
        One file of the pair.

    Returns
    -------
    Path or None
    """
    name = path.name
    for a, b in (("ampli", "phase"), ("phase", "ampli"), ("Ampli", "Phase"), ("Phase", "Ampli")):
        if a in name:
            other = path.with_name(name.replace(a, b))
            if other.is_file():
                return other
    return None


def read_bcom8(ampli: str | Path, phase: str | Path) -> np.ndarray:
    """The complex64 field of a b<>com 8-bit ampli/phase BMP pair (H, W, C).

    Parameters
    ----------
    ampli, phase : path
        The two BMPs (either order: the names say which is which).

    Returns
    -------
    ndarray
        complex64, (H, W, C).

    Raises
    ------
    HologramFileError
        Unreadable files or sizes that differ (naming both).
    """
    ampli, phase = Path(ampli), Path(phase)
    if "phase" in ampli.name.lower() and "ampli" in phase.name.lower():
        ampli, phase = phase, ampli
    a, p = _read_bmp(ampli), _read_bmp(phase)
    if a.shape != p.shape:
        raise HologramFileError(
            f"{ampli} is {a.shape} but {phase} is {p.shape}; expected the same size", ampli, phase
        )
    amp = a.astype(np.float64) / 255  # in double as NRSH, then complex64
    ph = p.astype(np.float64) * (2 * np.pi / 255)
    field = (amp * np.exp(1j * ph)).astype(np.complex64)
    return field if field.ndim == 3 else field[:, :, None]


def wut_set(path: Path) -> list[Path]:
    """The ``_R``, ``_G``, ``_B`` files of a WUT display set that ``path`` belongs to, in
    that order; ``[path]`` for a mono file.

    Parameters
    ----------
    path : Path
        A mono BMP or one file of an ``_R/_G/_B`` set.

    Returns
    -------
    list of Path

    Raises
    ------
    HologramFileError
        A file of the set is missing.
    """
    m = _WUT_RE.search(path.stem)
    if m is None:
        return [path]
    i = m.start(1)
    out = []
    for c in "RGB":
        other = path.with_name(path.stem[:i] + c + path.stem[i + 1 :] + path.suffix)
        if not other.is_file():
            raise HologramFileError(
                f"{path}: WUT colour set incomplete: {other.name} is missing", path, other
            )
        out.append(other)
    return out


def read_wut(paths: list[Path]) -> np.ndarray:
    """The real (float64) field of a WUT display hologram: one mono BMP or the R, G, B
    files, (H, W, C) raw 0..255 values.

    Parameters
    ----------
    paths : list of Path
        One mono BMP, or the R, G, B files in that order.

    Returns
    -------
    ndarray
        float64, (H, W, C).

    Raises
    ------
    HologramFileError
        Unreadable, colour BMPs in an R/G/B set, sizes that differ.
    """
    planes = []
    for p in paths:
        arr = _read_bmp(Path(p))
        if arr.ndim == 3 and len(paths) > 1:
            raise HologramFileError(f"{p}: a colour BMP in a WUT _R/_G/_B set (expected mono)", p)
        planes.append(arr)
    if any(pl.shape[:2] != planes[0].shape[:2] for pl in planes):
        sizes = ", ".join(
            f"{Path(p).name} {pl.shape[:2]}" for p, pl in zip(paths, planes, strict=True)
        )
        raise HologramFileError(f"WUT set sizes differ: {sizes}", *paths)
    if len(planes) == 1 and planes[0].ndim == 3:
        return planes[0].astype(np.float64)
    return np.stack([pl.astype(np.float64) for pl in planes], axis=2)


def bmp_shape(paths: list[Path]) -> tuple[int, int, int]:
    """(H, W, C) of a BMP hologram (a pair or set counts its planes once per colour).

    Parameters
    ----------
    paths : list of Path
        The hologram's BMP files.

    Returns
    -------
    (int, int, int)
    """
    h, w, nch = _bmp_size(Path(paths[0]))
    return h, w, nch if len(paths) != 3 else 3
