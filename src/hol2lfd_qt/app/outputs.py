"""Output folders are the user's: stage a run's files, then move them into place.

A run writes into a hidden staging folder beside its target
(``.<target>.partial-<pid>``) and moves the complete result into place at the end, so an
interrupted or failed run leaves the target as it was. Installing never deletes a file the
program did not make:

* the files a run made are listed, with their sizes and SHA-256, in a hidden record
  ``.hol2lfd-files.json`` in the target; a file counts as the program's own (*ours*) only
  while it still matches its record (a file the user edited is theirs again);
* every other file in the target is *foreign*: it is kept where it is, and a target that
  holds foreign files needs ``overwrite=True`` (then a foreign file is replaced only where
  the new result has a file of the same name);
* our files of an earlier run that the new result does not have are removed, so a folder
  never mixes two runs.

Staging folders left by a killed run (their process is gone) are removed by the next run;
an old folder set aside by a run killed while installing is put back. The rules are
described in docs/batch.md ("Output folders").
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
from collections.abc import Iterable, Iterator
from pathlib import Path

from hol2lfd_qt.errors import Hol2LFDError
from hol2lfd_qt.io.atomic import pid_alive
from hol2lfd_qt.io.readfile import read_limited, require_regular

PARTIAL = ".partial-"
OLD = ".old-"
#: The hidden record of the files a run made (in the target folder).
RECORD = ".hol2lfd-files.json"
#: Largest record read (bytes); a larger one is no record.
MAX_RECORD_BYTES = 64 * 2**20
#: Staging inside the target, when its parent folder is not writable (a mount point).
INNER = ".hol2lfd-partial-"


class OutputExistsError(Hol2LFDError):
    """The output folder holds files this program did not make (``--overwrite`` to write there).

    Parameters
    ----------
    folder : Path
        The target folder.
    foreign : list of str
        Its files (relative paths) that are not the program's own.
    """

    def __init__(self, folder: Path, foreign: list[str]):
        self.folder = Path(folder)
        self.foreign = list(foreign)
        shown = ", ".join(foreign[:3]) + (" ..." if len(foreign) > 3 else "")
        super().__init__(
            f"{folder}: not empty ({len(foreign)} file(s) this program did not make: "
            f"{shown}); use --overwrite to write there anyway (those files are kept unless "
            "a new output has the same name)"
        )


def _pid_of(name: str, marker: str) -> int:
    tail = name.rsplit(marker, 1)[-1]
    return int(tail) if tail.isdigit() else -1


def _stale(parent: Path, target_name: str, marker: str) -> list[Path]:
    prefix = f".{target_name}{marker}"
    if not parent.is_dir():
        return []
    return sorted(
        p
        for p in parent.iterdir()
        if p.name.startswith(prefix) and p.is_dir() and not pid_alive(_pid_of(p.name, marker))
    )


def clean_stale(parent: Path, target_name: str) -> list[Path]:
    """Remove staging folders of ``target_name`` in ``parent`` left by dead processes.

    Parameters
    ----------
    parent : Path
        The folder holding the target.
    target_name : str
        The target's name.

    Returns
    -------
    list of Path
        The folders removed.
    """
    removed = _stale(parent, target_name, PARTIAL)
    for p in removed:
        shutil.rmtree(p, ignore_errors=True)
    return removed


def restore_stale_old(parent: Path, target_name: str) -> None:
    """Finish the install of a run killed between its renames (see :func:`install`).

    The old folder set aside (``.<name>.old-<pid>``, its process gone) is put back when the
    target is missing; otherwise its files that the target lacks are moved into the
    target. Nothing in it is deleted (a file the target already has stays there).

    Parameters
    ----------
    parent : Path
        The folder holding the target.
    target_name : str
        The target's name.
    """
    final = parent / target_name
    for old in _stale(parent, target_name, OLD):
        if not final.exists():
            os.replace(old, final)
            continue
        for rel in sorted(files_under(old)):
            dst = final / rel
            if not dst.exists():
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(old / rel, dst)
        _remove_empty_dirs(old)


def files_under(folder: Path) -> set[str]:
    """Relative POSIX paths of every file under ``folder`` (empty when it does not exist).

    Parameters
    ----------
    folder : Path

    Returns
    -------
    set of str
    """
    if not folder.is_dir():
        return set()
    return {
        p.relative_to(folder).as_posix()
        for p in folder.rglob("*")
        if not p.is_dir() and not p.relative_to(folder).parts[0].startswith(INNER)
    }


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(require_regular(path), "rb") as f:
        while b := f.read(1 << 22):
            h.update(b)
    return h.hexdigest()


def write_record(
    folder: Path, files: Iterable[str] | None = None, known: dict | None = None
) -> Path:
    """Write ``folder``'s record of the files the program made (sizes and SHA-256).

    Parameters
    ----------
    folder : Path
        A staged result.
    files : iterable of str, optional
        Relative paths to record (default: every file under ``folder``).
    known : dict of Path to str, optional
        Hex SHA-256 digests already known (absolute path -> hex, e.g. hashed by the
        writer pool from the bytes it wrote); the other files are read and hashed.

    Returns
    -------
    Path
        The record file.
    """
    names = sorted(set(files if files is not None else files_under(folder)) - {RECORD})
    entries = {}
    known = {Path(k): v for k, v in (known or {}).items()}
    for rel in names:
        p = folder / rel
        entries[rel] = {"bytes": p.stat().st_size, "sha256": known.get(p) or _sha256(p)}
    path = folder / RECORD
    path.write_text(json.dumps({"format": 1, "files": entries}, indent=1) + "\n", "utf-8")
    return path


def owned_files(folder: Path) -> set[str]:
    """The files under ``folder`` that the program made and nobody changed since.

    A file is owned when the record lists it and its size and SHA-256 still match; the
    record itself is owned. A missing, unreadable or malformed record owns nothing.

    Parameters
    ----------
    folder : Path

    Returns
    -------
    set of str
        Relative POSIX paths.
    """
    try:
        data = json.loads(read_limited(folder / RECORD, limit=MAX_RECORD_BYTES))
        entries = data["files"]
        if not isinstance(entries, dict):
            return set()
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return set()
    owned = {RECORD}
    for rel, ent in entries.items():
        p = folder / str(rel)
        try:
            if (
                isinstance(ent, dict)
                and p.is_file()
                and p.stat().st_size == ent.get("bytes")
                and _sha256(p) == ent.get("sha256")
            ):
                owned.add(str(rel))
        except (OSError, ValueError):
            continue
    return owned


def check_target(final: Path, ours: Iterable[str] = (), *, overwrite: bool = False) -> set[str]:
    """Refuse a target that holds files not in ``ours`` (or not owned) unless ``overwrite``.

    Parameters
    ----------
    final : Path
        The target folder.
    ours : iterable of str
        Relative paths the caller knows it made (besides those :func:`owned_files` finds).
    overwrite : bool
        Accept foreign files (they are kept unless a new output has the same name).

    Returns
    -------
    set of str
        The target's files that are the program's own (replaceable).

    Raises
    ------
    OutputExistsError
        The target is a file, or holds foreign files and ``overwrite`` is False.
    """
    final = Path(final)
    if final.exists() and not final.is_dir():
        raise OutputExistsError(final, [final.name])
    present = files_under(final)
    owned = (set(ours) | owned_files(final)) & present
    foreign = sorted(present - owned)
    if foreign and not overwrite:
        raise OutputExistsError(final, foreign)
    return owned


def _remove_empty_dirs(folder: Path) -> None:
    for d in sorted((p for p in folder.rglob("*") if p.is_dir()), key=lambda p: -len(p.parts)):
        with contextlib.suppress(OSError):
            d.rmdir()  # only empty folders go
    with contextlib.suppress(OSError):
        folder.rmdir()


def install(staging: Path, final: Path, ours: Iterable[str] = ()) -> None:
    """Move the staged result into ``final``, keeping the foreign files that were there.

    ``final`` is swapped in by renames; the files of the old folder listed in ``ours`` and
    those the new result replaces are deleted, every other file is moved into the new
    folder.

    Parameters
    ----------
    staging : Path
        The complete result.
    final : Path
        The target folder.
    ours : iterable of str
        Relative paths of the old folder that the program made (see :func:`check_target`).
    """
    if not final.exists():
        os.replace(staging, final)
        return
    if final == Path.cwd().resolve() or os.path.ismount(final):
        _merge_into(staging, final, ours)  # a folder that must not be renamed
        return
    old = final.with_name(f".{final.name}{OLD}{os.getpid()}")
    os.replace(final, old)
    os.replace(staging, final)
    new = files_under(final)
    ours = set(ours)
    for rel in sorted(files_under(old)):
        src = old / rel
        if rel in ours or rel in new:
            src.unlink()
        else:
            dst = final / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
    _remove_empty_dirs(old)


def _merge_into(staging: Path, final: Path, ours: Iterable[str]) -> None:
    """:func:`install` file by file, for a target that cannot be renamed."""
    new = files_under(staging)
    for rel in sorted(set(ours) - new):
        with contextlib.suppress(FileNotFoundError):
            (final / rel).unlink()
    for rel in sorted(new):
        dst = final / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / rel, dst)
    shutil.rmtree(staging, ignore_errors=True)


def prepare(final: str | Path, *, ours: Iterable[str] = (), overwrite: bool = False) -> set[str]:
    """Tidy what killed runs left beside ``final`` and check it may be written.

    Parameters
    ----------
    final : path
        The target folder.
    ours : iterable of str
        Files the caller knows it made.
    overwrite : bool
        Accept foreign files.

    Returns
    -------
    set of str
        The target's files that the program made (see :func:`check_target`).

    Raises
    ------
    OutputExistsError
        See :func:`check_target`.
    """
    final = Path(final).resolve()
    restore_stale_old(final.parent, final.name)
    clean_stale(final.parent, final.name)
    for p in _stale(final, "hol2lfd", "-partial-"):  # inner staging: .hol2lfd-partial-<pid>
        shutil.rmtree(p, ignore_errors=True)
    return check_target(final, ours, overwrite=overwrite)


@contextlib.contextmanager
def staged_folder(
    final: str | Path,
    *,
    ours: Iterable[str] = (),
    overwrite: bool = False,
    known: dict | None = None,
) -> Iterator[Path]:
    """Yield a fresh staging folder for ``final``; on success install it (see :func:`install`).

    The record of the staged files is written before the install. On any exception (a
    cancel, an interrupt) the staging folder is removed and ``final`` is left as it was.

    Parameters
    ----------
    final : path
        The target folder.
    ours : iterable of str
        Files already in ``final`` that the caller made (replaceable), besides those the
        folder's record lists.
    overwrite : bool
        Write into a target that holds other files.
    known : dict of Path to str, optional
        Digests of staged files (absolute path -> hex SHA-256) that the body fills as it
        learns them (:attr:`~hol2lfd_qt.optics.sweep_types.SweepResult.sha256`); the
        record uses them instead of reading those files again.

    Yields
    ------
    Path
        The staging folder (empty).

    Raises
    ------
    OutputExistsError
        Before anything is written, when ``final`` holds foreign files and not
        ``overwrite``.
    """
    final = Path(final).resolve()
    owned = prepare(final, ours=ours, overwrite=overwrite)
    final.parent.mkdir(parents=True, exist_ok=True)
    staging, inside = _make_staging(final)
    try:
        yield staging
        write_record(staging, known=known)
        if inside:
            _merge_into(staging, final, owned)
        else:
            install(staging, final, owned)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _make_staging(final: Path) -> tuple[Path, bool]:
    """(a fresh staging folder, whether it is inside ``final``): beside the target, or
    inside it when the parent folder refuses (a mount point, a read-only parent)."""
    staging = final.with_name(f".{final.name}{PARTIAL}{os.getpid()}")
    try:
        if staging.exists():
            shutil.rmtree(staging)
        staging.mkdir()
        return staging, False
    except PermissionError:
        final.mkdir(exist_ok=True)
        staging = final / f"{INNER}{os.getpid()}"
        if staging.exists():
            shutil.rmtree(staging)
        staging.mkdir()
        return staging, True
