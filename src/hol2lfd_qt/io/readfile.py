"""Reading a user's file whole, with its limit, and refusing what is not a file.

Every reader of a file the user names (an NRSH config, a preset or job file, a sidecar,
a views.json, a quantised hologram...) goes through :func:`read_limited`; readers that
stream big files through a library (OpenEXR, Pillow, numpy) call :func:`require_regular`
first, and ``.npy`` files are loaded with :func:`load_npy`. The rules:

* only regular files are read (a symbolic link is followed to what it names): a FIFO, a
  character or block device (``/dev/zero``), a directory or a socket is refused with one
  line naming the file, before anything is read from it;
* the file is opened with ``O_NONBLOCK``, so a FIFO that appears between the check and the
  open (or one with no writer) never blocks;
* at most ``limit + 1`` bytes are read, and the limit applies to the bytes actually read,
  not to the size the system reports (a file that grows while it is read, or one in
  ``/proc`` reporting 0 bytes, is refused all the same).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np

from hol2lfd_qt.errors import FileRefusedError, HologramFileError, InputFileError

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISSOCK, "a socket"),
)

#: Bytes read at a time.
CHUNK = 1 << 20


def _kind(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a regular file"


def _refuse_mode(path: Path, mode: int, what: str) -> None:
    if not stat.S_ISREG(mode):
        raise FileRefusedError(f"{what} is {_kind(mode)}, not a regular file", path=path)


def require_regular(path: str | Path, *, what: str = "the file") -> Path:
    """Refuse ``path`` unless it names a regular file (links followed), without opening it.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for the message ("config", "views.json").

    Returns
    -------
    Path

    Raises
    ------
    FileNotFoundError, PermissionError
        As :func:`os.stat` raises them.
    FileRefusedError
        A FIFO, a device, a directory or a socket (also an :class:`OSError`).
    """
    path = Path(path)
    _refuse_mode(path, os.stat(path).st_mode, what)
    return path


def hologram_suffix(path: Path, suffixes: tuple[str, ...]) -> str:
    """The lower-case suffix of a hologram file that exists and is of one of ``suffixes``.

    Parameters
    ----------
    path : Path
        The file.
    suffixes : tuple of str
        The types the caller reads (``".exr"``, ``".mat"`` …).

    Returns
    -------
    str
        ``path``'s suffix, lower case.

    Raises
    ------
    HologramFileError
        The file is missing, or of another type (the message names the file and the
        types read).
    """
    if not path.exists():
        raise HologramFileError(f"{path}: file not found", path)
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise HologramFileError(
            f"{path}: unsupported file type (expected {', '.join(suffixes)})", path
        )
    return suffix


def read_limited(path: str | Path, *, limit: int | None, what: str = "the file") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes.

    Parameters
    ----------
    path : str or Path
        The file.
    limit : int or None
        Most bytes accepted; counted on the bytes read. None: no limit beyond the file's
        own end (a regular file's).
    what : str
        What the file is, for the messages.

    Returns
    -------
    bytes

    Raises
    ------
    FileNotFoundError, PermissionError, OSError
        As the system raises them.
    FileRefusedError
        Not a regular file, or more than ``limit`` bytes (``<path>: <what> is over
        <limit> bytes, the limit``).

    Examples
    --------
    >>> read_limited("/dev/zero", limit=10)  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    FileRefusedError: /dev/zero: the file is a character device, not a regular file
    """
    path = Path(path)
    require_regular(path, what=what)  # no open() at all on a device or a FIFO
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(path, flags | getattr(os, "O_NOCTTY", 0))
    try:
        st = os.fstat(fd)
        _refuse_mode(path, st.st_mode, what)  # replaced between the stat and the open
        parts, got = [], 0
        cap = None if limit is None else limit + 1
        while cap is None or got < cap:
            block = os.read(fd, CHUNK if cap is None else min(CHUNK, cap - got))
            if not block:
                break
            parts.append(block)
            got += len(block)
    finally:
        os.close(fd)
    if limit is not None and got > limit:
        size = max(st.st_size, got)
        text = f"{size} bytes" if st.st_size > limit else f"over {limit} bytes"
        raise FileRefusedError(f"{what} is {text}; the limit is {limit} bytes", path=path)
    return b"".join(parts)


def load_npy(path: str | Path, *, mmap_mode: str | None = None) -> np.ndarray:
    """A ``.npy`` array of numbers, with a message saying what is wrong with a bad file.

    numpy reports a file whose first bytes are damaged as holding pickled objects (it
    takes anything that is not ``\\x93NUMPY`` for a pickle); this reader checks the magic
    string, the header and the data size itself, and never unpickles.

    Parameters
    ----------
    path : str or Path
        The file (a regular file).
    mmap_mode : {None, "r"}
        As for :func:`numpy.load`.

    Returns
    -------
    ndarray

    Raises
    ------
    FileNotFoundError, OSError
        As the system raises them.
    FileRefusedError
        Not a regular file.
    InputFileError
        Not a ``.npy`` file, a damaged header, Python objects rather than numbers, or
        fewer data bytes than the header announces (the message says which).
    """
    path = require_regular(path, what=".npy file")
    fmt = np.lib.format
    with open(path, "rb") as fh:
        magic = fh.read(6)
        if magic != b"\x93NUMPY":
            start = f"it starts with {magic!r}" if magic else "it is empty"
            raise InputFileError(
                f"not a .npy file: {start}, not the magic string b'\\x93NUMPY'", path=path
            )
        version = tuple(fh.read(2))
        if version not in ((1, 0), (2, 0), (3, 0)):
            raise InputFileError(f"unknown .npy format version {version}", path=path)
        read_header = fmt.read_array_header_1_0 if version == (1, 0) else _header_2
        try:
            shape, _, dtype = read_header(fh)
        except Exception as err:  # numpy's header parser raises several types
            raise InputFileError(f"damaged .npy header ({_short(err)})", path=path) from None
        offset = fh.tell()
    if dtype.hasobject:
        raise InputFileError(
            f"holds Python objects (dtype {dtype}), not numbers; it is not read", path=path
        )
    need = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    have = os.stat(path).st_size - offset
    if have < need:
        raise InputFileError(
            f"truncated: the header announces {shape} {dtype} ({need} bytes of data), "
            f"the file holds {have}",
            path=path,
        )
    try:
        return np.load(path, mmap_mode=mmap_mode, allow_pickle=False)
    except (ValueError, OSError) as err:
        raise InputFileError(f"not a readable .npy file ({_short(err)})", path=path) from None


def _header_2(fh):
    return np.lib.format.read_array_header_2_0(fh)


def _short(err: BaseException, limit: int = 200) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."
