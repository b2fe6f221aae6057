"""Write MATLAB v7.3 (HDF5) files as MATLAB does: the 512-byte MAT header in the HDF5
user block, column-major arrays (an (H, W, C) array is an HDF5 dataset (C, W, H)),
complex as a {real, imag} compound, logical as uint8 with ``MATLAB_class = 'logical'``,
structs as groups (a dict value). Large arrays are chunked and written slab by slab.

Used by ``hol2lfd synth --family`` and the 16K benchmark; tests read its files with
hdf5storage too, and check the reader against hdf5storage's own files.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hol2lfd_qt.io.atomic import atomic_path

_CLASS = {
    np.dtype(np.float64): "double",
    np.dtype(np.float32): "single",
    np.dtype(np.complex128): "double",
    np.dtype(np.complex64): "single",
    np.dtype(np.bool_): "logical",
    np.dtype(np.uint8): "uint8",
    np.dtype(np.uint16): "uint16",
    np.dtype(np.int32): "int32",
}


def mat_header() -> bytes:
    """The 128-byte MAT-file header of a v7.3 file (text, subsystem offset, version
    0x0200, 'IM'), padded with zeros to the 512-byte user block.

    Returns
    -------
    bytes
        512 bytes.
    """
    text = (
        "MATLAB 7.3 MAT-file, Platform: hol2lfd_qt, Created on: "
        + time.strftime("%a %b %d %H:%M:%S %Y", time.gmtime(0))
        + " HDF5 schema 1.00 ."
    ).encode("ascii")
    head = text.ljust(116, b" ")[:116] + b"\x00" * 8 + b"\x00\x02" + b"IM"
    return head.ljust(512, b"\x00")


def _write_array(group, name: str, arr, chunk_rows: int | None) -> None:
    arr = np.asarray(arr)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        arr = arr.reshape(1, -1)  # a MATLAB row vector
    cls = _CLASS.get(arr.dtype)
    if cls is None:
        raise TypeError(f"{name}: cannot write {arr.dtype} as a MATLAB array")
    hshape = tuple(reversed(arr.shape))
    if np.iscomplexobj(arr):
        part = np.float64 if arr.dtype == np.complex128 else np.float32
        dtype = np.dtype([("real", part), ("imag", part)])
    elif arr.dtype == np.bool_:
        dtype = np.dtype(np.uint8)
    else:
        dtype = arr.dtype
    chunks = None
    if chunk_rows and arr.ndim >= 2 and arr.size * dtype.itemsize > (1 << 20):
        chunks = (*((1,) if arr.ndim == 3 else ()), min(chunk_rows, hshape[-2]), hshape[-1])
    ds = group.create_dataset(name, shape=hshape, dtype=dtype, chunks=chunks)
    ds.attrs["MATLAB_class"] = np.bytes_(cls.encode())
    if cls == "logical":
        ds.attrs["MATLAB_int_decode"] = np.int32(1)
    nch = arr.shape[2] if arr.ndim == 3 else 1
    step = chunks[-2] if chunks else max(1, (32 << 20) // max(1, arr.shape[0] * dtype.itemsize))
    for c in range(nch):
        for c0 in range(0, arr.shape[1], step):
            src = arr[:, c0 : c0 + step, c] if arr.ndim == 3 else arr[:, c0 : c0 + step]
            buf = np.empty(src.shape[::-1], dtype=dtype)
            if dtype.names:
                buf["real"], buf["imag"] = src.real.T, src.imag.T
            else:
                buf[...] = src.T
            sel = np.s_[c, c0 : c0 + step, :] if arr.ndim == 3 else np.s_[c0 : c0 + step, :]
            ds[sel] = buf


def _write_group(group, data: dict, chunk_rows) -> None:
    for key, value in data.items():
        if isinstance(value, dict):
            sub = group.create_group(key)
            sub.attrs["MATLAB_class"] = np.bytes_(b"struct")
            _write_group(sub, value, chunk_rows)
        else:
            _write_array(group, key, value, chunk_rows)


def write_mat73(path: str | Path, data: dict, *, chunk_rows: int | None = 64) -> Path:
    """Write ``data`` ({name: array or dict of them}) as a MATLAB v7.3 file (atomically).

    Parameters
    ----------
    path : path
    data : dict
        numpy (H, W[, C]) arrays (complex, float, bool, small ints) or nested dicts
        (structs such as ``{"CGH": {"Hol": X, "setup": {"pp": ..., "wlen": ...}}}``).
    chunk_rows : int or None
        HDF5 chunks of this many MATLAB columns per colour for arrays over 1 MiB (None:
        contiguous).

    Returns
    -------
    Path
    """
    import h5py

    path = Path(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w", userblock_size=512, libver="earliest") as fh:
            _write_group(fh, data, chunk_rows)
        with open(tmp, "r+b") as fh:
            fh.write(mat_header()[:128])
    return path
