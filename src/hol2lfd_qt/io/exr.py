"""Read and write BCOM-style EXR pairs (real part, imaginary part).

A BCOM hologram is two OpenEXR files of the same size, one holding the real part and one
the imaginary part of the complex field, with one channel per colour (``R``, ``G``, ``B`` in
wavelength order 640/532/473 nm). Single-channel files (any one channel name) are accepted
too. Pixels may be half or float32; they are combined into one complex64 array.

Memory: the header's size is checked against the memory available before anything is
allocated; the complex64 result (8 bytes per sample) is then allocated once and filled
stripe by stripe (OpenEXR's thread pool decoding each stripe), so reading a pair holds the
result plus one stripe of float32 rows. OpenEXR's own messages (printed on stderr) go into
the one error line; values that are not finite or beyond ±1e20 are refused with channel,
row and column.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.hologram import BCOM_WAVELENGTHS_M, Hologram
from hol2lfd_qt.io.atomic import atomic_path

#: Channel orders we recognise, in wavelength order.
_RGB = ("R", "G", "B")


@dataclass(frozen=True)
class ExrInfo:
    """Header facts of one EXR file.

    Parameters
    ----------
    path : Path
        The file.
    width, height : int
        Data-window size, pixels.
    channels : tuple of str
        Channel names, in colour order (R, G, B) when RGB, else sorted.
    """

    path: Path
    width: int
    height: int
    channels: tuple[str, ...]  # in colour order (R, G, B) when RGB, else sorted


def _openexr():
    import OpenEXR

    return OpenEXR


def _imath():
    import Imath

    return Imath


_THREADS_SET = False


def _init_threads(OpenEXR) -> None:
    """Size OpenEXR's process-wide decoding pool once: ``$HOL2LFD_EXR_THREADS`` or the
    usable cores (at most 8)."""
    global _THREADS_SET
    if _THREADS_SET:
        return
    env = os.environ.get("HOL2LFD_EXR_THREADS", "")
    n = int(env) if env.strip().isdigit() else min(8, len(os.sched_getaffinity(0)))
    OpenEXR.set_global_thread_count(n)
    _THREADS_SET = True


def _order_channels(names) -> tuple[str, ...]:
    names = set(names)
    if set(_RGB) <= names:
        return _RGB
    return tuple(sorted(names))


def read_exr_info(path: str | Path) -> ExrInfo:
    """Read the header of one EXR file (size and channel names) without its pixels.

    Parameters
    ----------
    path : str or Path
        The EXR file.

    Returns
    -------
    ExrInfo
        Its data-window size and channel names (R, G, B first when present).

    Raises
    ------
    HologramFileError
        A missing file, not an OpenEXR file, a damaged header (OpenEXR's own message in
        the line) or an empty image.
    """
    path = Path(path)
    if not path.exists():
        raise HologramFileError(f"{path}: file not found", path)
    if not path.is_file():
        raise HologramFileError(f"{path}: not a file", path)
    OpenEXR = _openexr()
    if not _openexr_call(path, "cannot read it", lambda: OpenEXR.isOpenExrFile(str(path))):
        raise HologramFileError(f"{path}: not an OpenEXR file", path)
    hdr = _openexr_call(
        path,
        "cannot read the EXR header",
        lambda: OpenEXR.File(str(path), separate_channels=True, header_only=True).header(),
    )
    try:
        (x0, y0), (x1, y1) = (tuple(int(v) for v in a) for a in hdr["dataWindow"])
        names = [str(c.name) for c in hdr["channels"]]
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise HologramFileError(f"{path}: malformed EXR header ({err})", path) from err
    width, height = x1 - x0 + 1, y1 - y0 + 1
    channels = _order_channels(names)
    if width <= 0 or height <= 0 or not channels:
        raise HologramFileError(
            f"{path}: empty image ({width}x{height}, channels {channels})", path
        )
    return ExrInfo(path, width, height, channels)


def check_pair(real: str | Path, imag: str | Path) -> tuple[ExrInfo, ExrInfo]:
    """Validate that two EXR files form a pair: both readable, same size, same channels.

    Parameters
    ----------
    real, imag : str or Path
        The two EXR files.

    Returns
    -------
    (ExrInfo, ExrInfo)
        Their headers.

    Raises
    ------
    HologramFileError
        A file is unreadable, or the sizes or channel sets differ (naming both files).
    """
    ri, ii = read_exr_info(real), read_exr_info(imag)
    if (ri.width, ri.height) != (ii.width, ii.height):
        raise HologramFileError(
            f"real and imaginary parts differ in size: {ri.path} is {ri.width}x{ri.height}, "
            f"{ii.path} is {ii.width}x{ii.height} (width x height)",
            ri.path,
            ii.path,
        )
    if set(ri.channels) != set(ii.channels):
        raise HologramFileError(
            f"real and imaginary parts have different channels: {ri.path} has "
            f"{','.join(ri.channels)}, {ii.path} has {','.join(ii.channels)}",
            ri.path,
            ii.path,
        )
    return ri, ii


#: Rows decoded per call: the only temporary beside the complex64 field (a 16384-wide RGB
#: stripe of float32 is 48 MiB).
STRIPE_ROWS = 256
#: Values beyond this magnitude are not a plausible field (byte damage in the pixel data
#: decodes to values up to 1e38); they are refused with channel, row and column.
MAX_ABS = 1e20


def _capture_stderr():
    """Context manager capturing what the OpenEXR library prints on fd 2 (see
    :func:`_openexr_call`)."""
    import tempfile

    class _Capture(contextlib.AbstractContextManager):
        text = ""

        def __enter__(self):
            sys.stderr.flush()
            self._saved = os.dup(2)
            self._tmp = tempfile.TemporaryFile()
            os.dup2(self._tmp.fileno(), 2)
            return self

        def __exit__(self, *exc):
            sys.stderr.flush()
            os.dup2(self._saved, 2)
            os.close(self._saved)
            self._tmp.seek(0)
            self.text = self._tmp.read().decode("utf-8", "replace")
            self._tmp.close()
            return False

    return _Capture()


#: OpenEXR's messages about a file printed during calls that succeeded (path -> lines):
#: added to a later error about the same file (a damaged chunk table is reported when the
#: header is read, the read fails later).
_NOTES: dict[Path, list[str]] = {}
#: Files whose notes are kept at most (the oldest are dropped).
_MAX_NOTED = 64


def _openexr_call(path: Path, what: str, fn):
    """Run ``fn()`` with the OpenEXR library's stderr captured: on an error its lines go
    into the one error message; on success OpenEXR's lines about ``path`` are kept for a
    later error about it and anything else printed is passed on to stderr."""
    with _capture_stderr() as cap:
        try:
            value = fn()
            err = None
        except Exception as e:  # the binding raises OSError/ValueError/RuntimeError
            value, err = None, e
    prefix = f"{path}: "
    ours = [ln for ln in cap.text.splitlines() if ln.strip()]
    said = [ln[len(prefix) :].strip() for ln in ours if ln.startswith(prefix)]
    if said:
        _NOTES.setdefault(path, []).extend(said)
        while len(_NOTES) > _MAX_NOTED:  # a long GUI session reads many files
            _NOTES.pop(next(iter(_NOTES)))
    notes = _NOTES.get(path, [])
    others = [ln for ln in ours if not ln.startswith(prefix)]
    if err is None:
        if others:
            sys.stderr.write("\n".join(others) + "\n")
        return value
    _NOTES.pop(path, None)
    detail = "; ".join(dict.fromkeys([f"{err}".strip() or type(err).__name__, *notes, *others]))
    raise HologramFileError(f"{path}: {what} ({detail[:400]})", path) from err


def _fail(path: Path, message: str):
    """Raise the HologramFileError ``path: message``, with OpenEXR's earlier lines about it."""
    notes = list(dict.fromkeys(_NOTES.pop(path, [])))
    detail = f" (OpenEXR: {'; '.join(notes)[:300]})" if notes else ""
    raise HologramFileError(f"{path}: {message}{detail}", path)


def available_memory_bytes() -> int:
    """Memory this process may still allocate: ``MemAvailable`` of /proc/meminfo, lowered
    to the cgroup's limit minus its usage where one is set.

    Returns
    -------
    int
        Bytes (a large number where the system does not say).
    """
    avail = 1 << 62
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                avail = int(line.split()[1]) * 1024
    with contextlib.suppress(OSError, ValueError):
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit != "max":
            used = int(Path("/sys/fs/cgroup/memory.current").read_text())
            avail = min(avail, int(limit) - used)
    return max(avail, 0)


def check_pair_memory(info: ExrInfo) -> int:
    """Refuse a pair whose complex64 field would not fit in memory, before allocating it.

    Parameters
    ----------
    info : ExrInfo
        The real part's header (the imaginary part has the same size).

    Returns
    -------
    int
        The bytes the read needs (field plus one decoded stripe).

    Raises
    ------
    HologramFileError
        Naming the file, its size and the memory needed and available.
    """
    nch = len(info.channels)
    need = info.width * info.height * nch * 8 + STRIPE_ROWS * info.width * nch * 4
    avail = available_memory_bytes()
    if need > avail:
        raise HologramFileError(
            f"{info.path}: the header claims {info.width}x{info.height} pixels x {nch} "
            f"channel(s); reading the pair needs {need / 2**30:.1f} GiB, "
            f"{avail / 2**30:.1f} GiB are available",
            info.path,
        )
    return need


def _check_values(info: ExrInfo, name: str, pix: np.ndarray, row0: int) -> None:
    """Refuse non-finite or implausibly large (|x| > :data:`MAX_ABS`) values, naming the
    channel, row and column of the first."""
    bad = ~(np.abs(pix) <= MAX_ABS)  # True for NaN too
    if not bad.any():
        return
    r, col = (int(x) for x in np.argwhere(bad)[0])
    v = float(pix[r, col])
    kind = (
        "non-finite value(s) (NaN or Inf)"
        if not np.isfinite(v)
        else (f"value(s) beyond ±{MAX_ABS:g} (damaged pixel data?)")
    )
    raise HologramFileError(
        f"{info.path}: channel {name} has {int(bad.sum())} {kind} in rows "
        f"{row0}..{row0 + pix.shape[0] - 1}, first {v:g} at row {row0 + r}, column {col}",
        info.path,
    )


def _read_channels(info: ExrInfo, out: np.ndarray, part: str) -> None:
    """Decode ``info``'s channels into the real or imaginary part of ``out`` (H, W, C),
    :data:`STRIPE_ROWS` rows at a time (OpenEXR's thread pool decodes each stripe's
    blocks in parallel; half pixels are converted to float32 by the library)."""
    OpenEXR, Imath = _openexr(), _imath()
    _init_threads(OpenEXR)
    ifl = _openexr_call(info.path, "cannot open the EXR", lambda: OpenEXR.InputFile(str(info.path)))
    try:
        if not _openexr_call(info.path, "cannot read the EXR", ifl.isComplete):
            _fail(info.path, "the file is truncated or incomplete (missing pixel blocks)")
        hdr = ifl.header()
        y_first = int(hdr["dataWindow"].min.y)
        for name in info.channels:
            ch = hdr["channels"][name]
            if (int(ch.xSampling), int(ch.ySampling)) != (1, 1):
                raise HologramFileError(
                    f"{info.path}: channel {name} is subsampled ({ch.xSampling}x"
                    f"{ch.ySampling}; subsampled channels are not supported)",
                    info.path,
                )
        view = out.real if part == "real" else out.imag
        float_t = Imath.PixelType(Imath.PixelType.FLOAT)
        for r0 in range(0, info.height, STRIPE_ROWS):
            r1 = min(info.height, r0 + STRIPE_ROWS)
            bufs = _openexr_call(
                info.path,
                "cannot read the EXR pixels",
                lambda r0=r0, r1=r1: ifl.channels(
                    list(info.channels), float_t, y_first + r0, y_first + r1 - 1
                ),
            )
            for c, (name, buf) in enumerate(zip(info.channels, bufs, strict=True)):
                pix = np.frombuffer(buf, np.float32).reshape(r1 - r0, info.width)
                _check_values(info, name, pix, r0)
                view[r0:r1, :, c] = pix
            del bufs
    finally:
        _openexr_call(info.path, "cannot close the EXR", ifl.close)


def read_pair(
    real: str | Path,
    imag: str | Path,
    *,
    pitch: float | tuple[float, float] = 0.4e-6,
    wavelengths: tuple[float, ...] | None = None,
    name: str | None = None,
) -> Hologram:
    """Read a real/imaginary EXR pair into a :class:`~hol2lfd_qt.Hologram`.

    Parameters
    ----------
    real, imag : path
        The two EXR files.
    pitch : float or (float, float)
        Pixel pitch in metres (x, y); NRSH configs give it, BCOM uses 0.4 µm.
    wavelengths : tuple of float, optional
        One per channel in metres; defaults to the BCOM 640/532/473 nm for RGB files.
    name : str, optional
        Hologram name; defaults to the real file's stem without ``_real``.

    Returns
    -------
    Hologram
        The complex64 field (H, W, C), its pitch, wavelengths, name and source files.

    Raises
    ------
    HologramFileError
        Missing file, not an EXR, sizes or channel sets differ, a header claiming more
        memory than is available, a truncated or damaged file (OpenEXR's message in the
        line), non-finite or implausible (|x| > 1e20) values located by channel, row and
        column, an empty image; the message names the file(s) and what differs.
    """
    try:
        return _read_pair(real, imag, pitch, wavelengths, name)
    finally:
        for p in (real, imag):
            _NOTES.pop(Path(p), None)


def _read_pair(real, imag, pitch, wavelengths, name) -> Hologram:
    """:func:`read_pair` without the clean-up of OpenEXR's notes."""
    ri, ii = check_pair(real, imag)
    nch = len(ri.channels)
    if wavelengths is None:
        if nch == 3:
            wavelengths = BCOM_WAVELENGTHS_M
        elif nch == 1:
            wavelengths = (BCOM_WAVELENGTHS_M[1],)
        else:
            raise HologramFileError(f"{ri.path}: {nch} channels; give the wavelengths", ri.path)
    wavelengths = tuple(float(w) for w in np.atleast_1d(wavelengths))
    if len(wavelengths) != nch:
        raise HologramFileError(
            f"{ri.path}: {nch} channel(s) ({','.join(ri.channels)}) but {len(wavelengths)} "
            "wavelength(s) in the config",
            ri.path,
        )
    check_pair_memory(ri)
    field = np.empty((ri.height, ri.width, nch), dtype=np.complex64)
    _read_channels(ri, field, "real")
    _read_channels(ii, field, "imag")
    if name is None:
        stem = ri.path.stem
        for suffix in ("_real", "_re", "_Real", "_REAL"):
            if stem.endswith(suffix):
                stem = stem[: -len(suffix)]
                break
        name = stem
    return Hologram(
        field=field, pitch=pitch, wavelengths=wavelengths, name=name, source=(ri.path, ii.path)
    )


def write_pair(
    hologram: Hologram,
    out_dir: str | Path,
    *,
    name: str | None = None,
    half: bool = False,
    channel_names: tuple[str, ...] | None = None,
) -> tuple[Path, Path]:
    """Write ``hologram`` as ``<name>_real.exr`` and ``<name>_imag.exr`` (atomically).

    ``half`` stores 16-bit floats (as some BCOM sets do); otherwise float32. Channels are
    named R, G, B for three channels, ``Y`` for one, else ``C0``, ``C1``, ...

    Parameters
    ----------
    hologram : Hologram
        The field (H, W, C) to write.
    out_dir : str or Path
        The folder (created).
    name : str or None
        File stem (default the hologram's name).
    half : bool
        Store float16 instead of float32.
    channel_names : tuple of str or None
        One name per channel (default R, G, B / Y / C0...).

    Returns
    -------
    (Path, Path)
        The real and imaginary files.
    """
    OpenEXR = _openexr()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    name = name or hologram.name
    nch = hologram.channels
    if channel_names is None:
        channel_names = (
            _RGB if nch == 3 else ("Y",) if nch == 1 else tuple(f"C{i}" for i in range(nch))
        )
    dtype = np.float16 if half else np.float32
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    paths = []
    for part in ("real", "imag"):
        src = hologram.field.real if part == "real" else hologram.field.imag
        chans = {
            n: np.ascontiguousarray(src[:, :, c], dtype=dtype) for c, n in enumerate(channel_names)
        }
        target = out_dir / f"{name}_{part}.exr"
        with atomic_path(target) as tmp:
            OpenEXR.File(header, chans).write(str(tmp))
        paths.append(target)
        del chans
    return paths[0], paths[1]


def pair_paths(folder: str | Path, name: str) -> tuple[Path, Path]:
    """The conventional ``<name>_real.exr`` / ``<name>_imag.exr`` paths in ``folder``.

    Parameters
    ----------
    folder : str or Path
        The folder.
    name : str
        The hologram's name.

    Returns
    -------
    (Path, Path)
        The real and imaginary paths (not checked).
    """
    folder = Path(folder)
    return folder / f"{name}_real.exr", folder / f"{name}_imag.exr"


def find_pairs(folder: str | Path) -> list[tuple[Path, Path]]:
    """All ``*_real.exr`` files in ``folder`` that have an ``*_imag.exr`` partner.

    Parameters
    ----------
    folder : str or Path
        The folder searched (not recursively).

    Returns
    -------
    list of (Path, Path)
        The pairs, sorted by name.
    """
    folder = Path(folder)
    out = []
    for real in sorted(folder.glob("*_real.exr")):
        imag = real.with_name(real.name[: -len("_real.exr")] + "_imag.exr")
        if imag.exists():
            out.append((real, imag))
    return out


def file_size(path: str | Path) -> int:
    """The size of a file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    int
        Bytes.
    """
    return os.stat(path).st_size
