"""numpy hologram files: ``.npy`` (one array) and ``.npz`` (named arrays).

Arrays are (H, W) or (H, W, C) in numpy order: complex (read as complex64), real (float32
or float64 kept) or bool (a binary hologram). A ``.npy`` is memory-mapped, so listing it
reads only its header. Pickled objects are refused. Every failure is one
:class:`~hol2lfd_qt.errors.HologramFileError` naming the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import HologramFileError, InputFileError
from hol2lfd_qt.io.readfile import load_npy

#: The variable name of a ``.npy`` file's single array.
NPY_VARIABLE = "array"


def _kind(dtype: np.dtype) -> str:
    if dtype.kind == "b":
        return "binary"
    return "complex" if dtype.kind == "c" else "real"


def _check(path: Path, name: str, arr: np.ndarray) -> np.ndarray:
    if arr.dtype.kind not in "biufc" or arr.dtype.names is not None:
        raise HologramFileError(f"{path}: {name} is not numeric ({arr.dtype})", path)
    if arr.ndim not in (2, 3) or min(arr.shape[:2]) < 1:
        raise HologramFileError(
            f"{path}: {name} has shape {arr.shape}; expected (H, W) or (H, W, C)", path
        )
    return arr


def npy_arrays(path: str | Path) -> dict[str, tuple[tuple[int, ...], str]]:
    """The arrays of a ``.npy``/``.npz`` file as {name: (shape, kind)}, values not read.

    Parameters
    ----------
    path : path

    Returns
    -------
    dict of str to ((int, ...), str)

    Raises
    ------
    HologramFileError
        Unreadable, pickled or not numeric.
    """
    path = Path(path)
    out = {}
    if path.suffix.lower() == ".npy":
        arr = _open_npy(path)
        out[NPY_VARIABLE] = (arr.shape, _kind(arr.dtype))
        return out
    with _open_npz(path) as z:
        for name in z.files:
            try:
                arr = z[name]
            except Exception as err:  # a damaged member: zlib, header, CRC errors
                raise HologramFileError(f"{path}: cannot read {name} ({err})", path) from None
            out[name] = (arr.shape, _kind(arr.dtype))
    return out


def _open_npy(path: Path) -> np.ndarray:
    """The memory-mapped array (:func:`~hol2lfd_qt.io.readfile.load_npy` says what is wrong
    with a bad file: not a .npy, a damaged header, objects, cut short)."""
    try:
        return load_npy(path, mmap_mode="r")
    except InputFileError as err:
        raise HologramFileError(f"{path}: not a readable .npy file ({err.reason})", path) from None
    except OSError as err:
        raise HologramFileError(f"{path}: not a readable .npy file ({err})", path) from None


def _open_npz(path: Path):
    try:
        z = np.load(path, allow_pickle=False)
    except Exception as err:  # numpy's header parser raises SyntaxError, TokenError...
        raise HologramFileError(f"{path}: not a readable .npz file ({err})", path) from None
    if not isinstance(z, np.lib.npyio.NpzFile):
        raise HologramFileError(f"{path}: not a .npz archive", path)
    return z


def read_npy(path: str | Path, variable: str | None = None) -> np.ndarray:
    """The hologram array of a ``.npy`` file, or array ``variable`` of a ``.npz`` (its only
    array when None): complex64 for complex data, float32/float64 or bool as stored.

    Parameters
    ----------
    path : path
    variable : str, optional
        The array of a ``.npz``.

    Returns
    -------
    ndarray

    Raises
    ------
    HologramFileError
        Missing, unreadable, pickled, not (H, W[, C]), no such array, several arrays and no
        ``variable``, non-finite values.
    """
    path = Path(path)
    if not path.is_file():
        raise HologramFileError(f"{path}: file not found", path)
    if path.suffix.lower() == ".npy":
        name = NPY_VARIABLE
        arr = _check(path, name, _open_npy(path))
    else:
        with _open_npz(path) as z:
            names = list(z.files)
            if variable is None:
                if len(names) != 1:
                    raise HologramFileError(
                        f"{path}: {len(names)} arrays ({', '.join(names) or 'none'}); name one"
                        " with --variable",
                        path,
                    )
                variable = names[0]
            if variable not in names:
                raise HologramFileError(
                    f"{path}: no array {variable!r} (has {', '.join(names) or 'none'})", path
                )
            name = variable
            try:
                arr = _check(path, name, z[variable])
            except HologramFileError:
                raise
            except Exception as err:  # a damaged member: zlib, header, CRC errors
                raise HologramFileError(f"{path}: cannot read {name} ({err})", path) from None
    try:
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is refused below
            if arr.dtype.kind == "c":
                arr = np.asarray(arr, dtype=np.complex64)
            elif arr.dtype.kind in "iu":
                arr = np.asarray(arr, dtype=np.float64)
            else:
                arr = np.array(arr)
    except (OSError, ValueError) as err:  # a truncated memory map
        raise HologramFileError(f"{path}: cannot read the array ({err})", path) from None
    if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
        raise HologramFileError(
            f"{path}: {name} has non-finite values (NaN, Inf or beyond float32)", path
        )
    return arr
