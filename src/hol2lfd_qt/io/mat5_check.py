"""A structural check of MAT v5/v6/v7 files before scipy reads them.

scipy's C reader trusts the element tags: a damaged data-type code (seen under fuzzing: a
real-part tag of type 231) crashes the process with a segmentation fault. This module walks
every element (decompressing v7's compressed ones) and checks what scipy relies on: known
data types, array classes and flags, dimensions, names, data sizes that match the
dimensions and fit inside their element, nested struct and cell elements. Anything else is
one :class:`~hol2lfd_qt.errors.HologramFileError` naming the file.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import HologramFileError

#: miTYPE -> item size of the numeric data types.
_ITEM = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 9: 8, 12: 8, 13: 8, 16: 1, 17: 2, 18: 4}
_MATRIX, _COMPRESSED = 14, 15
_NUMERIC_CLASSES = {4, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15}  # char, double ... uint64
_CELL, _STRUCT = 1, 2
_MAX_DEPTH = 32


class _Bad(Exception):
    pass


def _tag(buf: memoryview, pos: int, order: str) -> tuple[int, int, int]:
    """(type, nbytes, data offset) of the tag at ``pos`` (small data elements too)."""
    if pos + 8 > len(buf):
        raise _Bad(f"a tag at byte {pos} runs past its element")
    word = int(np.frombuffer(buf[pos : pos + 4], dtype=f"{order}u4")[0])
    if word >> 16:
        return word & 0xFFFF, word >> 16, pos + 4
    n = int(np.frombuffer(buf[pos + 4 : pos + 8], dtype=f"{order}u4")[0])
    return word, n, pos + 8


def _next(pos_data: int, n: int, small: bool) -> int:
    return pos_data + (4 if small else n + (-n % 8))


def _sub(buf, pos, order, want=None) -> tuple[int, int, int, int]:
    """(type, nbytes, data offset, next offset) of a subelement, checked."""
    t, n, d = _tag(buf, pos, order)
    small = d == pos + 4
    if t not in _ITEM and t != _MATRIX:
        raise _Bad(f"unknown data type {t} at byte {pos}")
    if want is not None and t not in want:
        raise _Bad(f"data type {t} at byte {pos} (expected {sorted(want)})")
    if (small and n > 4) or d + n > len(buf):
        raise _Bad(f"an element of {n} bytes at byte {pos} runs past its parent")
    return t, n, d, _next(d, n, small)


def _matrix(buf: memoryview, order: str, depth: int) -> None:
    """Check the body of one miMATRIX element."""
    if depth > _MAX_DEPTH:
        raise _Bad("structs nested too deeply")
    if len(buf) == 0:
        return  # an empty matrix element (empty cell entries)
    _, n, d, pos = _sub(buf, 0, order, {6})
    if n != 8:
        raise _Bad("array flags of a wrong size")
    flags = int(np.frombuffer(buf[d : d + 4], dtype=f"{order}u4")[0])
    cls, cplx = flags & 0xFF, bool(flags & 0x800)
    _, n, d, pos = _sub(buf, pos, order, {5})
    if n < 8 or n % 4:
        raise _Bad("dimensions of a wrong size")
    dims = np.frombuffer(buf[d : d + n], dtype=f"{order}i4")
    if (dims < 0).any():
        raise _Bad(f"negative dimensions {dims.tolist()}")
    count = int(np.prod(dims.astype(np.int64)))
    _, _, _, pos = _sub(buf, pos, order, {1, 2})  # the name
    if cls in _NUMERIC_CLASSES:
        for _part in range(2 if cplx else 1):
            t, n, _, pos = _sub(buf, pos, order, set(_ITEM))
            if cls != 4 and n != count * _ITEM[t]:  # char data may be UTF-8
                raise _Bad(f"{n} data bytes for {count} values of type {t}")
    elif cls == _STRUCT:
        _, n, d, pos = _sub(buf, pos, order, {5})
        flen = int(np.frombuffer(buf[d : d + 4], dtype=f"{order}i4")[0]) if n >= 4 else 0
        _, n, _, pos = _sub(buf, pos, order, {1})
        if flen <= 0 or n % flen:
            raise _Bad("struct field names of a wrong size")
        for _ in range(count * (n // flen)):
            t, n, d, pos = _sub(buf, pos, order, {_MATRIX})
            _matrix(buf[d : d + n], order, depth + 1)
    elif cls == _CELL:
        for _ in range(count):
            t, n, d, pos = _sub(buf, pos, order, {_MATRIX})
            _matrix(buf[d : d + n], order, depth + 1)
    elif cls not in (3, 5, 16, 17):  # objects, sparse, functions, opaque: not read here
        raise _Bad(f"unknown array class {cls}")


def check_v5(path: str | Path) -> None:
    """Walk every element of a MAT v5/v6/v7 file (see the module docstring).

    Parameters
    ----------
    path : path

    Raises
    ------
    HologramFileError
        A damaged structure, naming the file and the element's byte offset.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise HologramFileError(f"{path}: cannot read ({err.strerror or err})", path) from None
    order = "<" if data[126:128] == b"IM" else ">"
    pos = 128
    try:
        while pos < len(data):
            if len(data) - pos < 8:
                break  # trailing padding
            t, n, d = _tag(memoryview(data), pos, order)
            if d + n > len(data):
                raise _Bad(f"an element of {n} bytes at byte {pos} runs past the end (truncated?)")
            body = memoryview(data)[d : d + n]
            if t == _COMPRESSED:
                try:
                    body = memoryview(zlib.decompress(body))
                except zlib.error as err:
                    raise _Bad(f"compressed element at byte {pos} is damaged ({err})") from None
                t2, n2, d2 = _tag(body, 0, order)
                if t2 != _MATRIX or d2 + n2 > len(body):
                    raise _Bad(f"compressed element at byte {pos} holds no array")
                body = body[d2 : d2 + n2]
            elif t != _MATRIX:
                raise _Bad(f"unknown top-level element type {t} at byte {pos}")
            _matrix(body, order, 0)
            pos = d + n
    except _Bad as err:
        raise HologramFileError(f"{path}: damaged MATLAB v5/v7 file: {err}", path) from None
