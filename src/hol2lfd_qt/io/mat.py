"""MATLAB .mat files: v5/v6/v7 (scipy.io) and v7.3 (HDF5, h5py), as the JPEG Pleno
database stores its holograms.

v7.3 is HDF5 behind a 512-byte MATLAB header. MATLAB writes arrays column-major, so an
(H, W, C) MATLAB array is an HDF5 dataset of shape (C, W, H); complex arrays are a compound
{real, imag} of float32 (single) or float64 (double); logical arrays are uint8 with the
attribute ``MATLAB_class = 'logical'``; structs are groups (``CGH/Hol``, ``CGH/setup/pp``).
Variables are named with dots (``CGH.Hol``) in both versions.

:func:`read_variable` returns numpy's (H, W, C) order: complex64 for complex arrays, float
(as stored) for real ones, bool for logical ones. A v7.3 array is read slab by slab along
MATLAB's column axis into the preallocated result (one slab per worker thread in flight),
so the peak is the result plus a few slabs. Every failure is one
:class:`~hol2lfd_qt.errors.HologramFileError` naming the file.
"""

from __future__ import annotations

import contextlib
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import HologramFileError
from hol2lfd_qt.io import exr
from hol2lfd_qt.io.mat5_check import check_v5

#: Bytes of one v7.3 slab read by a worker (the extra memory is about workers x this).
SLAB_BYTES = 32 * 2**20
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_NUMERIC = {
    "double": np.float64,
    "single": np.float32,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "logical": np.bool_,
}


@dataclass(frozen=True)
class MatVariable:
    """One array of a .mat file, as listed (not read).

    Parameters
    ----------
    name : str
        Dotted name (``CGH.Hol``).
    shape : tuple of int
        numpy (row-major) shape, as :func:`read_variable` returns it.
    mclass : str
        MATLAB class (``double``, ``single``, ``logical``, ``uint8``...).
    complex : bool or None
        Complex values; None where the listing does not say (v5 arrays outside structs,
        which are not read to list them).
    """

    name: str
    shape: tuple[int, ...]
    mclass: str
    complex: bool | None = False

    @property
    def kind(self) -> str:
        """``binary`` (logical), ``complex``, ``real`` or ``numeric`` (not known yet)."""
        if self.mclass == "logical":
            return "binary"
        return {True: "complex", False: "real", None: "numeric"}[self.complex]

    @property
    def nbytes_complex64(self) -> int:
        """Bytes of this array as complex64."""
        return int(np.prod(self.shape, dtype=np.int64)) * 8


def mat_version(path: str | Path) -> str:
    """The MAT-file version of ``path`` from its header: ``"7.3"`` (HDF5) or ``"5"``
    (v5, v6 and v7 share this layout).

    Parameters
    ----------
    path : path

    Returns
    -------
    str

    Raises
    ------
    HologramFileError
        Not a MAT v5 or v7.3 file (v4 files are refused too), or unreadable.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(520)
    except OSError as err:
        raise HologramFileError(f"{path}: cannot read ({err.strerror or err})", path) from None
    if len(head) >= 520 and head[512:520] == _HDF5_SIGNATURE:
        return "7.3"
    if head[:8] == _HDF5_SIGNATURE:
        return "7.3"
    if len(head) >= 128 and head[126:128] in (b"IM", b"MI") and head[:6] == b"MATLAB":
        return "5"
    raise HologramFileError(
        f"{path}: not a MATLAB v5/v7/v7.3 file (no MAT-file header; v4 files are not read)",
        path,
    )


# -- v7.3 ------------------------------------------------------------------------------


def _h5open(path: Path):
    import h5py

    try:
        return h5py.File(path, "r")
    except (OSError, ValueError) as err:
        raise HologramFileError(
            f"{path}: not a readable HDF5 (MATLAB v7.3) file ({_short(err)})", path
        ) from None


def _short(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text[:200] or type(err).__name__


def _mclass(obj) -> str:
    v = obj.attrs.get("MATLAB_class", b"")
    if isinstance(v, np.ndarray):
        v = v.tobytes()
    return v.decode("ascii", "replace") if isinstance(v, bytes) else str(v)


def _is_complex_dtype(dt) -> bool:
    return dt.names is not None and set(dt.names) == {"real", "imag"}


def _h5_variables(group, prefix: str, out: list[MatVariable]) -> None:
    import h5py

    for key in group:
        if not isinstance(key, str) or key.startswith("#"):  # MATLAB's #refs# and #subsystem#
            continue
        try:
            obj = group[key]
        except (KeyError, OSError, ValueError):
            continue
        name = f"{prefix}{key}"
        if isinstance(obj, h5py.Group):
            _h5_variables(obj, name + ".", out)
            continue
        if not isinstance(obj, h5py.Dataset) or "MATLAB_empty" in obj.attrs:
            continue
        cls = _mclass(obj) or ("double" if obj.dtype.kind == "f" else str(obj.dtype))
        if cls not in _NUMERIC:
            continue
        out.append(MatVariable(name, tuple(reversed(obj.shape)), cls, _is_complex_dtype(obj.dtype)))


def _h5_dataset(fh, path: Path, name: str):
    import h5py

    obj = fh
    for part in name.split("."):
        try:
            obj = obj[part] if isinstance(obj, h5py.Group) else None
        except (KeyError, OSError, ValueError):
            obj = None
        if obj is None:
            break
    if not isinstance(obj, h5py.Dataset):
        have = ", ".join(v.name for v in list_variables(path)) or "none"
        raise HologramFileError(f"{path}: no array variable {name!r} (has {have})", path)
    return obj


def _slabs(dset, itemsize: int) -> list[tuple[int, int, int]]:
    """(channel, col0, col1) blocks of a (C, W, H) or (W, H) dataset, aligned to its chunks."""
    shape = dset.shape
    nch, ncol, nrow = (1, *shape) if len(shape) == 2 else shape
    step = max(1, SLAB_BYTES // max(1, nrow * itemsize))
    if dset.chunks is not None:
        c = dset.chunks[-2]
        step = max(c, step // c * c)
    return [(ch, c0, min(ncol, c0 + step)) for ch in range(nch) for c0 in range(0, ncol, step)]


def _read_h5(path: Path, name: str, dset, out: np.ndarray, threads: int) -> None:
    """Fill ``out`` (H, W, C) from ``dset`` (C, W, H) slab by slab; worker threads convert
    and transpose while h5py (which serialises HDF5 calls) reads the next slab."""
    two_d = dset.ndim == 2
    cplx = _is_complex_dtype(dset.dtype)
    is_logical = _mclass(dset) == "logical"

    def work(block):
        ch, c0, c1 = block
        sel = np.s_[c0:c1, :] if two_d else np.s_[ch, c0:c1, :]
        buf = np.empty((c1 - c0, dset.shape[-1]), dtype=dset.dtype)
        try:
            dset.read_direct(buf, source_sel=sel)
        except (OSError, ValueError, RuntimeError, TypeError) as err:
            raise HologramFileError(
                f"{path}: cannot read {name} columns {c0}..{c1 - 1} (truncated or damaged"
                f" file? {_short(err)})",
                path,
            ) from None
        target = out[:, c0:c1, ch]
        with np.errstate(over="ignore", invalid="ignore"):  # checked below
            if cplx:
                target.real = buf["real"].T
                target.imag = buf["imag"].T
            else:
                target[...] = (buf != 0).T if is_logical else buf.T
        if target.dtype.kind in "fc" and not np.isfinite(target).all():
            _non_finite(path, name, c0, c1)
        return None

    blocks = _slabs(dset, dset.dtype.itemsize)
    if threads <= 1 or len(blocks) == 1:
        for b in blocks:
            work(b)
        return
    with ThreadPoolExecutor(max_workers=threads) as pool:
        pending = []
        for b in blocks:
            pending.append(pool.submit(work, b))
            if len(pending) >= threads:
                pending.pop(0).result()
        for f in pending:
            f.result()


def _non_finite(path: Path, name: str, c0: int, c1: int):
    raise HologramFileError(
        f"{path}: {name} has non-finite values (NaN, Inf or beyond float32) in columns"
        f" {c0}..{c1 - 1}",
        path,
    )


def _out_dtype(mclass: str, cplx: bool, dtype) -> np.dtype:
    if mclass == "logical":
        return np.dtype(np.bool_)
    if cplx:
        return np.dtype(np.complex64)
    return np.dtype(np.float32 if dtype == np.float32 else np.float64)


def _check_memory(path: Path, name: str, shape, dtype: np.dtype) -> None:
    need = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    avail = exr.available_memory_bytes()
    if need > avail:
        raise HologramFileError(
            f"{path}: {name} claims {'x'.join(map(str, shape))} {dtype} values; reading it "
            f"needs {need / 2**30:.1f} GiB, {avail / 2**30:.1f} GiB are available",
            path,
        )


def _read_v73(path: Path, name: str, threads: int) -> np.ndarray:
    with contextlib.closing(_h5open(path)) as fh:
        dset = _h5_dataset(fh, path, name)
        if dset.ndim not in (1, 2, 3):
            raise HologramFileError(
                f"{path}: {name} has {dset.ndim} dimensions (expected up to 3)", path
            )
        cplx = _is_complex_dtype(dset.dtype)
        if dset.dtype.names is not None and not cplx:
            raise HologramFileError(f"{path}: {name} is a compound, not a complex array", path)
        mcls = _mclass(dset)
        if dset.dtype.kind not in "fiub" and not cplx:
            raise HologramFileError(f"{path}: {name} is not numeric ({mcls or dset.dtype})", path)
        if dset.ndim == 1:
            return np.asarray(dset[()]).astype(_out_dtype(mcls, cplx, dset.dtype))
        shape = tuple(reversed(dset.shape))  # (H, W) or (H, W, C)
        dtype = _out_dtype(mcls, cplx, dset.dtype if not cplx else None)
        if not cplx and dtype.kind == "f":
            dtype = np.dtype(np.float32 if dset.dtype == np.float32 else np.float64)
        _check_memory(path, name, shape, dtype)
        out = np.empty(shape if len(shape) == 3 else (*shape, 1), dtype=dtype)
        try:
            _read_h5(path, name, dset, out, threads)
        except (OSError, RuntimeError) as err:
            raise HologramFileError(f"{path}: cannot read {name} ({_short(err)})", path) from None
        return out if len(shape) == 3 else out[:, :, 0]


# -- v5 / v7 ---------------------------------------------------------------------------


_CHECKED: dict[tuple, bool] = {}


def _v5_checked(path: Path) -> None:
    """Run io.mat5_check on ``path`` once per (size, mtime) before scipy reads it."""

    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    if key not in _CHECKED:
        check_v5(path)
        if len(_CHECKED) > 64:
            _CHECKED.clear()
        _CHECKED[key] = True


def _v5_complex_flags(path: Path) -> dict[str, bool]:
    """{name: complex} of a v5/v7 file's top-level arrays, from each array's flags (the
    first bytes of each element, decompressed where v7 compressed it); {} on any
    surprise (the caller then reads the array to find out)."""
    out: dict[str, bool] = {}
    with contextlib.suppress(Exception), open(path, "rb") as fh:
        head = fh.read(128)
        order = "<" if head[126:128] == b"IM" else ">"
        while True:
            tag = fh.read(8)
            if len(tag) < 8:
                break
            mdtype, nbytes = np.frombuffer(tag, dtype=f"{order}u4")
            start = fh.tell()
            if mdtype == 15:  # miCOMPRESSED
                import zlib

                body = zlib.decompressobj().decompress(fh.read(min(int(nbytes), 4096)), 256)
            else:
                body = tag + fh.read(min(int(nbytes), 256))
            _v5_parse_header(body, order, out)
            fh.seek(start + int(nbytes))
    return out


def _v5_parse_header(body: bytes, order: str, out: dict[str, bool]) -> None:
    """Add {name: complex} for the miMATRIX element at the start of ``body``."""
    u4 = np.dtype(f"{order}u4")
    if int(np.frombuffer(body[:4], u4)[0]) != 14:  # miMATRIX
        return
    flags = int(np.frombuffer(body[16:20], u4)[0])
    pos = 24  # after the flags subelement
    dims_bytes = int(np.frombuffer(body[pos + 4 : pos + 8], u4)[0])
    pos += 8 + dims_bytes + (-dims_bytes % 8)
    small = int(np.frombuffer(body[pos : pos + 4], u4)[0])
    if small >> 16:  # small data element: size in the upper half
        n = small >> 16
        name = body[pos + 4 : pos + 4 + n]
    else:
        n = int(np.frombuffer(body[pos + 4 : pos + 8], u4)[0])
        name = body[pos + 8 : pos + 8 + n]
    out[name.decode("latin1")] = bool(flags & 0x800)


def _v5_variables(path: Path) -> list[MatVariable]:
    import scipy.io

    _v5_checked(path)
    try:
        top = scipy.io.whosmat(str(path))
    except Exception as err:  # scipy raises many kinds on damaged files
        raise HologramFileError(
            f"{path}: not a readable MATLAB file ({_short(err)})", path
        ) from None
    flags = _v5_complex_flags(path)
    out = []
    for name, shape, cls in top:
        if cls == "struct":
            data = _v5_load(path, name)
            _v5_walk(data, name, out)
        elif cls in _NUMERIC:
            cplx = False if cls == "logical" else flags.get(name)
            out.append(MatVariable(name, tuple(shape), cls, cplx))
    return out


def _v5_walk(data, prefix: str, out: list[MatVariable]) -> None:
    if isinstance(data, dict):
        for k, v in data.items():
            _v5_walk(v, f"{prefix}.{k}", out)
    elif isinstance(data, np.ndarray) and data.dtype.kind in "fciub":
        cls = {"b": "logical", "c": "double"}.get(data.dtype.kind, str(data.dtype))
        cls = "double" if cls == "float64" else "single" if cls == "float32" else cls
        out.append(MatVariable(prefix, data.shape, cls, np.iscomplexobj(data)))
    elif isinstance(data, float | int) and not isinstance(data, bool):
        out.append(MatVariable(prefix, (1, 1), "double"))


def _v5_load(path: Path, top: str):
    import scipy.io

    _v5_checked(path)
    try:
        data = scipy.io.loadmat(str(path), variable_names=[top], simplify_cells=True)
    except Exception as err:  # scipy raises many kinds on damaged files
        raise HologramFileError(
            f"{path}: not a readable MATLAB file ({_short(err)})", path
        ) from None
    if top not in data:
        raise HologramFileError(f"{path}: no variable {top!r}", path)
    return data[top]


def _v5_is_logical(path: Path, top: str) -> bool:
    import scipy.io

    with contextlib.suppress(Exception):
        return any(n == top and c == "logical" for n, _, c in scipy.io.whosmat(str(path)))
    return False


def _read_v5(path: Path, name: str) -> np.ndarray:
    top, *rest = name.split(".")
    data = _v5_load(path, top)
    for part in rest:
        data = data.get(part) if isinstance(data, dict) else None
    if isinstance(data, float | int) and not isinstance(data, bool):
        data = np.asarray(data, dtype=np.float64)
    if not isinstance(data, np.ndarray) or data.dtype.kind not in "fciub":
        have = ", ".join(v.name for v in list_variables(path)) or "none"
        raise HologramFileError(f"{path}: no array variable {name!r} (has {have})", path)
    if data.ndim < 2:  # scipy's squeeze of a row vector or a scalar: MATLAB's 1 x N
        data = data.reshape(1, -1)
    if data.dtype.kind == "b" or (not rest and _v5_is_logical(path, top)):
        return data != 0
    if np.iscomplexobj(data):
        with np.errstate(over="ignore", invalid="ignore"):  # checked below
            out = data.astype(np.complex64)
    else:
        out = data if data.dtype in (np.float32, np.float64) else data.astype(np.float64)
    if out.dtype.kind in "fc" and not np.isfinite(out).all():
        raise HologramFileError(
            f"{path}: {name} has non-finite values (NaN, Inf or beyond float32)", path
        )
    return out


# -- public ----------------------------------------------------------------------------


def list_variables(path: str | Path) -> list[MatVariable]:
    """The numeric arrays of a .mat file (struct fields with dotted names), not read.

    Parameters
    ----------
    path : path

    Returns
    -------
    list of MatVariable

    Raises
    ------
    HologramFileError
        Not a readable MAT v5/v7/v7.3 file.
    """
    path = Path(path)
    if mat_version(path) == "5":
        return _v5_variables(path)
    out: list[MatVariable] = []
    with contextlib.closing(_h5open(path)) as fh:
        try:
            _h5_variables(fh, "", out)
        except Exception as err:  # h5py raises many kinds on damaged metadata
            raise HologramFileError(
                f"{path}: damaged HDF5 structure ({_short(err)})", path
            ) from None
    return out


def read_variable(path: str | Path, name: str, *, threads: int | None = None) -> np.ndarray:
    """Read array ``name`` (dotted for struct fields) of a .mat file.

    Parameters
    ----------
    path : path
    name : str
        ``Hol``, ``CGH.Hol``, ``CGH.setup.pp``...
    threads : int, optional
        Worker threads for v7.3 files (default: the CPU count, at most 8).

    Returns
    -------
    ndarray
        numpy (H, W[, C]) order; complex64 (complex), float32/float64 (real, as stored)
        or bool (logical).

    Raises
    ------
    HologramFileError
        Missing file or variable, not numeric, more memory than available, a truncated or
        damaged file, non-finite values; one line naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise HologramFileError(f"{path}: file not found", path)
    if threads is None:
        threads = min(8, os.cpu_count() or 1)
    if mat_version(path) == "5":
        return _read_v5(path, name)
    return _read_v73(path, name, threads)


def read_numbers(
    path: str | Path, name: str, variables: list[MatVariable] | None = None
) -> tuple[float, ...] | None:
    """The values of a small real variable (``CGH.setup.pp``, ``wlen``), or None when the
    file has no such variable (looked up in ``variables`` when given) or it is not a small
    real array.

    Parameters
    ----------
    path : path
    name : str
        Dotted variable name.
    variables : list of MatVariable, optional
        The file's listing (saves reading it again).

    Returns
    -------
    tuple of float or None
        The values in MATLAB's (column-major) order.
    """
    path = Path(path)
    if variables is not None:
        match = [v for v in variables if v.name == name]
        if not match or int(np.prod(match[0].shape)) > 16:
            return None
    try:
        arr = read_variable(path, name, threads=1)
    except HologramFileError:
        return None
    if arr.dtype.kind not in "fiu" or arr.size > 16:
        return None
    return tuple(float(x) for x in np.ravel(arr, order="F"))
