"""Validation of user documents (presets, job files): one place for types and limits.

Every check raises :class:`~hol2lfd_qt.errors.PresetError` naming the file and the dotted
field, and says what was expected. The limits are stated in the messages:

* documents larger than :data:`MAX_DOCUMENT_BYTES` are refused before they are parsed;
* documents must be UTF-8 text;
* tables and lists may nest at most :data:`MAX_DEPTH` levels;
* names (job, preset, output) are at most :data:`MAX_NAME_CHARS` characters;
* numbers must be finite; integers fit the ranges each field states.

The schema the checks enforce is described in docs/batch.md ("Presets" and "Job files").
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path
from typing import Any

from hol2lfd_qt.errors import FileRefusedError, PresetError
from hol2lfd_qt.io.readfile import read_limited

#: Largest preset or job file read (bytes).
MAX_DOCUMENT_BYTES = 4 * 1024 * 1024
#: Deepest nesting of tables and lists in a preset or job file.
MAX_DEPTH = 16
#: Longest job, preset or output name (characters).
MAX_NAME_CHARS = 200
#: Longest free-text string (descriptions, notes, URLs), in characters.
MAX_TEXT_CHARS = 20_000


def read_document(path: Path, *, what: str) -> dict:
    """Read a TOML or JSON document (by suffix) with the size, encoding and depth limits.

    Parameters
    ----------
    path : Path
        The file; ``.json`` is JSON, anything else TOML.
    what : str
        What the file is ("preset", "job file"), for the messages.

    Returns
    -------
    dict
        The parsed top-level table.

    Raises
    ------
    PresetError
        Missing or unreadable file, larger than :data:`MAX_DOCUMENT_BYTES`, not UTF-8,
        not valid TOML/JSON, nested deeper than :data:`MAX_DEPTH`, or not a table at the top.
    """
    path = Path(path)
    if not path.exists():
        raise PresetError(f"{what} not found", path=path)
    try:
        raw = read_limited(path, limit=MAX_DOCUMENT_BYTES, what=what)
    except FileRefusedError as err:
        raise err.relabel(PresetError, path=path) from None
    except OSError as err:
        raise PresetError(f"cannot read {what} ({err.strerror or err})", path=path) from err
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise PresetError(
            f"not UTF-8 text (byte {err.start}: {raw[err.start : err.start + 1]!r})", path=path
        ) from None
    kind = "JSON" if path.suffix.lower() == ".json" else "TOML"
    _check_bracket_depth(text, path, kind)
    try:
        data = (
            json.loads(text, parse_constant=_no_constant) if kind == "JSON" else tomllib.loads(text)
        )
    except (json.JSONDecodeError, tomllib.TOMLDecodeError, ValueError) as err:
        raise PresetError(f"not valid {kind} ({err})", path=path) from None
    except RecursionError:
        raise PresetError(f"nested deeper than {MAX_DEPTH} levels", path=path) from None
    check_depth(data, path=path)
    if not isinstance(data, dict):
        raise PresetError(f"expected a table at the top, got {type(data).__name__}", path=path)
    return data


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def _check_bracket_depth(text: str, path: Path, kind: str) -> None:
    """Refuse deep nesting before the parser recurses into it (a linear scan)."""
    depth = 0
    in_str = None
    escape = False
    for ch in text:
        if in_str:
            if escape:
                escape = False
            elif ch == "\\" and in_str == '"':
                escape = True
            elif ch == in_str or ch == "\n":
                in_str = None
            continue
        if ch in "\"'" and (kind == "TOML" or ch == '"'):
            in_str = ch
        elif ch in "[{":
            depth += 1
            if depth > MAX_DEPTH + 1:
                raise PresetError(f"nested deeper than {MAX_DEPTH} levels", path=path)
        elif ch in "]}":
            depth = max(0, depth - 1)


def check_depth(value: Any, *, path: Path | None, limit: int = MAX_DEPTH) -> None:
    """Raise :class:`PresetError` when tables/lists in ``value`` nest deeper than ``limit``.

    Parameters
    ----------
    value : Any
        The parsed document (or part of it).
    path : Path or None
        The document, for the message.
    limit : int
        Deepest nesting allowed (levels).

    Raises
    ------
    PresetError
        Nested deeper than ``limit``.
    """
    stack = [(value, 0)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict | list):
            if d > limit:
                raise PresetError(f"nested deeper than {limit} levels", path=path)
            items = v.values() if isinstance(v, dict) else v
            stack.extend((x, d + 1) for x in items)


def check_keys(table: dict, known, *, path, field: str) -> None:
    """Refuse keys of ``table`` not in ``known`` (the message lists the known ones).

    Parameters
    ----------
    table : dict
        The table whose keys are checked.
    known : Collection of str
        The keys allowed.
    path : Path or None
        The document, for the message.
    field : str
        Dotted name of ``table`` (the unknown key is appended to it).

    Raises
    ------
    PresetError
        A key of ``table`` is not in ``known``.
    """
    for key in table:
        if key not in known:
            raise PresetError(
                f"unknown key (expected one of {', '.join(sorted(known))})",
                path=path,
                field=join(field, str(key)[:MAX_NAME_CHARS]),
            )


def join(prefix: str, key: str) -> str:
    """Dotted field name: ``join("job[0]", "sweep")`` is ``job[0].sweep``.

    Parameters
    ----------
    prefix : str
        Dotted name of the enclosing table; empty at the top level.
    key : str
        The key inside it.

    Returns
    -------
    str
        ``prefix.key``, or ``key`` when ``prefix`` is empty.
    """
    return f"{prefix}.{key}" if prefix else key


def expect_table(value: Any, *, path, field: str) -> dict:
    """``value`` if it is a table (dict), else :class:`PresetError`.

    Parameters
    ----------
    value : Any
        The value to check.
    path : Path or None
        The document, for the message.
    field : str
        Dotted field name of ``value``, for the message.

    Returns
    -------
    dict
        ``value`` itself.

    Raises
    ------
    PresetError
        ``value`` is not a table.
    """
    if not isinstance(value, dict):
        raise PresetError(f"expected a table, got {_show(value)}", path=path, field=field)
    return value


def expect_str(value: Any, *, path, field: str, max_chars: int = MAX_TEXT_CHARS) -> str:
    """``value`` if it is a string of at most ``max_chars`` characters without NUL.

    Parameters
    ----------
    value : Any
        The value to check.
    path : Path or None
        The document, for the message.
    field : str
        Dotted field name of ``value``, for the message.
    max_chars : int
        Longest string allowed (characters).

    Returns
    -------
    str
        ``value`` itself.

    Raises
    ------
    PresetError
        Not a string, longer than ``max_chars``, or containing NUL.
    """
    if not isinstance(value, str):
        raise PresetError(f"expected a string, got {_show(value)}", path=path, field=field)
    if len(value) > max_chars:
        raise PresetError(
            f"expected at most {max_chars} characters, got {len(value)}", path=path, field=field
        )
    if "\0" in value:
        raise PresetError("a NUL character is not allowed", path=path, field=field)
    return value


def expect_name(value: Any, *, path, field: str) -> str:
    """A plain file/folder name: non-empty, at most :data:`MAX_NAME_CHARS` characters, no
    path separators, no control characters, not starting with a dot.

    Parameters
    ----------
    value : Any
        The value to check.
    path : Path or None
        The document, for the message.
    field : str
        Dotted field name of ``value``, for the message.

    Returns
    -------
    str
        ``value`` itself.

    Raises
    ------
    PresetError
        ``value`` is not such a name.
    """
    s = expect_str(value, path=path, field=field, max_chars=MAX_NAME_CHARS)
    if (
        not s
        or s.startswith(".")
        or any(c in s for c in "/\\")
        or any(ord(c) < 32 or ord(c) == 127 for c in s)
    ):
        raise PresetError(
            f"expected a plain name (no '/', '\\', control characters or leading '.'), "
            f"got {_show(s)}",
            path=path,
            field=field,
        )
    return s


def expect_bool(value: Any, *, path, field: str) -> bool:
    """``value`` if it is true or false.

    Parameters
    ----------
    value : Any
        The value to check.
    path : Path or None
        The document, for the message.
    field : str
        Dotted field name of ``value``, for the message.

    Returns
    -------
    bool
        ``value`` itself.

    Raises
    ------
    PresetError
        ``value`` is not a bool.
    """
    if not isinstance(value, bool):
        raise PresetError(f"expected true or false, got {_show(value)}", path=path, field=field)
    return value


def expect_int(value: Any, *, path, field: str, lo: int, hi: int) -> int:
    """``value`` if it is an integer (not a bool) within ``lo..hi``.

    Parameters
    ----------
    value : Any
        The value to check.
    path : Path or None
        The document, for the message.
    field : str
        Dotted field name of ``value``, for the message.
    lo, hi : int
        Inclusive bounds.

    Returns
    -------
    int
        ``value`` itself.

    Raises
    ------
    PresetError
        Not an integer, or outside ``lo..hi``.
    """
    if isinstance(value, bool) or not isinstance(value, int):
        raise PresetError(f"expected an integer, got {_show(value)}", path=path, field=field)
    if not lo <= value <= hi:
        raise PresetError(
            f"expected an integer {lo}..{hi}, got {_show(value)}", path=path, field=field
        )
    return value


def expect_number(
    value: Any, *, path, field: str, lo: float = -math.inf, hi: float = math.inf
) -> float:
    """``value`` as a float if it is a finite number within ``lo..hi`` (inclusive).

    Parameters
    ----------
    value : Any
        The value to check (int or float, not bool).
    path : Path or None
        The document, for the message.
    field : str
        Dotted field name of ``value``, for the message.
    lo, hi : float
        Inclusive bounds; unbounded by default.

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    PresetError
        Not a number, too large for a float, not finite, or outside ``lo..hi``.
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise PresetError(f"expected a number, got {_show(value)}", path=path, field=field)
    try:
        x = float(value)
    except OverflowError:
        raise PresetError(f"number too large: {_show(value)}", path=path, field=field) from None
    if not math.isfinite(x):
        raise PresetError(f"expected a finite number, got {_show(value)}", path=path, field=field)
    if not lo <= x <= hi:
        raise PresetError(f"expected {lo:g}..{hi:g}, got {x:g}", path=path, field=field)
    return x


def expect_numbers(
    value: Any, *, path, field: str, length: int | None = None, max_len: int = 64, **bounds
) -> tuple[float, ...]:
    """A list of finite numbers (exactly ``length`` of them when given).

    Parameters
    ----------
    value : Any
        The value to check: a list (or tuple) of numbers.
    path : Path or None
        The document, for the message.
    field : str
        Dotted field name of ``value``, for the message.
    length : int, optional
        Exact number of items required.
    max_len : int
        Most items allowed.
    **bounds
        ``lo`` and ``hi`` passed to :func:`expect_number` for each item.

    Returns
    -------
    tuple of float
        The numbers.

    Raises
    ------
    PresetError
        Not a list, wrong length, empty or longer than ``max_len``, or an item that
        :func:`expect_number` refuses.
    """
    if not isinstance(value, list | tuple):
        raise PresetError(f"expected a list of numbers, got {_show(value)}", path=path, field=field)
    if length is not None and len(value) != length:
        raise PresetError(f"expected {length} numbers, got {len(value)}", path=path, field=field)
    if not value or len(value) > max_len:
        raise PresetError(
            f"expected 1..{max_len} numbers, got {len(value)}", path=path, field=field
        )
    return tuple(expect_number(x, path=path, field=field, **bounds) for x in value)


def _show(value: Any, limit: int = 60) -> str:
    """A short repr for messages (never the whole of a huge value)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"an integer of {value.bit_length()} bits"
    text = repr(value) if not isinstance(value, dict | list) else type(value).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."
