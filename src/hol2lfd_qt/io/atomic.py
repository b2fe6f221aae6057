"""Atomic file writes: a temporary file in the target folder, then ``os.replace``.

A crash or an exception mid-write never leaves a truncated file at the target path; the
temporary file of a killed process is removed by the next write of the same target.
"""

from __future__ import annotations

import contextlib
import glob
import os
import secrets
from collections.abc import Iterator
from pathlib import Path


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists (on this machine).

    Parameters
    ----------
    pid : int
        A process id; 0 or less is never alive.

    Returns
    -------
    bool
        True also for a process owned by someone else.
    """
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def clean_stale_parts(path: str | Path) -> list[Path]:
    """Remove temporary files of ``path`` left by killed processes.

    A temporary file is ``.<stem>.<pid>-<random>.part<suffix>`` beside its target; one whose
    process no longer exists can only be the remains of a killed write.

    Parameters
    ----------
    path : path
        The target file.

    Returns
    -------
    list of Path
        The files removed.
    """
    path = Path(path)
    removed = []
    pattern = f".{glob.escape(path.stem)}.*.part{glob.escape(path.suffix)}"
    for p in path.parent.glob(pattern):
        pid = p.name[len(path.stem) + 2 :].split("-", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not pid_alive(int(pid)):
            with contextlib.suppress(FileNotFoundError):
                p.unlink()
                removed.append(p)
    return removed


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    The temporary name (``.<stem>.<pid>-<random>.part<suffix>``) keeps the target's suffix, so
    writers that pick a format from the extension (Pillow, OpenEXR, numpy) still work. On
    error (or an interrupt) the temporary file is removed.

    Parameters
    ----------
    path : path
        The final file; its folder is created if needed.

    Yields
    ------
    Path
        The temporary file to write.

    >>> with atomic_path("out.png") as tmp:          # doctest: +SKIP
    ...     image.save(tmp)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_parts(path)
    # The clean-up is armed before the file exists: an interrupt (SIGINT/SIGTERM raise in
    # the main thread between any two calls) right after it is created still removes it.
    made = None
    try:
        for _ in range(100):
            made = path.parent / (
                f".{path.stem}.{os.getpid()}-{secrets.token_hex(4)}.part{path.suffix}"
            )
            try:
                os.close(_create_exclusive(made))
                break
            except FileExistsError:  # a name this process used already: another one
                made = None
        else:
            raise FileExistsError(f"{path.parent}: no free temporary name")
        yield made
        os.replace(made, path)
    except BaseException:
        if made is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(made)
        raise


def _create_exclusive(path: Path) -> int:
    """Create ``path`` (it must not exist) with open()'s mode under the umask; its fd."""
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : path
    data : bytes

    Returns
    -------
    Path
        ``path``.
    """
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Parameters
    ----------
    path : path
    text : str

    Returns
    -------
    Path
        ``path``.
    """
    return write_bytes(path, text.encode("utf-8"))
